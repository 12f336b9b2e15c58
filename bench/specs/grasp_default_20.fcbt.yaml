fcbt_spec: 1
name: the grasp tree over 20 seeds at the default variation (fcbt test bench/specs/...)
tree: ../../tasks/grasp.yaml
world: {variation: default, seeds: {start: 200, count: 20}}
expect:
  success_rate: 0.95
  max_ticks: 150
