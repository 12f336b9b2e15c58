"""The names and defaults the parser offers without importing the components are those of the components."""

from fcbt.cli import catalogue


def test_the_worlds_and_variations_are_the_registered_ones():
    from fcbt.hw.sim.worlds.world import variation_names, world_names

    assert list(catalogue.WORLDS) == world_names()
    assert list(catalogue.VARIATIONS) == variation_names()


def test_the_sensors_are_the_presets():
    from fcbt.hw.sensor.presets import preset_names

    assert preset_names() == catalogue.SENSORS


def test_the_perturbations_are_the_registered_ones():
    import fcbt.hw.sim.perturb  # noqa: F401  (registers the built-in perturbations)
    from fcbt.hw.sim.perturb.perturbation import perturbation_names

    assert list(catalogue.PERTURBATIONS) == perturbation_names()


def test_the_defaults_are_the_configs_defaults():
    from fcbt.evaluation.schedule import PoolConfig
    from fcbt.run.observer import RunConfig

    assert RunConfig.max_ticks == catalogue.MAX_TICKS
    assert (PoolConfig().timeout_s, PoolConfig().retries) == (catalogue.EPISODE_TIMEOUT_S, catalogue.EPISODE_RETRIES)
