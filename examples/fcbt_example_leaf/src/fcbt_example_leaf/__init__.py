"""An fcbt plugin: the ``check_depth`` leaf, registered through the ``fcbt.nodes`` entry point."""
