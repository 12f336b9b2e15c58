fcbt_spec: 1
name: the grasp tree over 20 seeds at the default variation (the target is 0.98)
tree: ../../tasks/grasp.yaml
world: {variation: default, seeds: {start: 200, count: 20}}
expect:
  success_rate: 0.98
  max_ticks: 150
