"""The names and defaults that ``fcbt``'s options offer (worlds, variations, sensor models, perturbations, the
tick limit, the episode pool's timeout and retries), written out so that building the parser, and so
``fcbt --help``, imports none of the components they name. tests/cli/test_catalogue.py holds each to the
registry or dataclass it stands for."""

WORLDS = ("grasp", "pick_and_stow", "shape_sorter", "wheel_insertion", "localise")  # fcbt.hw.sim.worlds
VARIATIONS = ("default", "wide", "extreme", "lighting", "colour", "size")  # every registered world's, in order
SENSORS = ("ideal", "sr300", "d405", "d435", "kinect_v1")  # fcbt.hw.sensor.presets, ideal first
PERTURBATIONS = ("moved", "slip", "clutter", "occluder")  # fcbt.hw.sim.perturb
MAX_TICKS = 1500  # RunConfig.max_ticks
EPISODE_TIMEOUT_S = 900.0  # PoolConfig.timeout_s
EPISODE_RETRIES = 2  # PoolConfig.retries
