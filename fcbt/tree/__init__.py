"""The tree language: YAML with lines, the node-type registry, loading and validation, schema, drawing."""
