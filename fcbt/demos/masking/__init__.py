"""Object masks for a demo recorded without them: proposed from the demo's own depth, gripper and colour
(``propose``), and written into its dataset with a confidence per object and frame (``store``)."""
