# Does the colour-tolerant grasp tree hold up as well as the plain one? 2 trees x 2 variations x 2 sensor
# models x 50 held-out seeds = 400 episodes:  .venv/bin/fcbt sweep sweeps/grasp_robustness.yaml --ray
fcbt_sweep: 1
name: grasp robustness
trees: [../tasks/grasp.yaml, ../tasks/grasp_any_colour.yaml]
variations: [default, colour]
sensors: [ideal, sr300]
seeds: {start: 5000, count: 50}
max_ticks: 400
