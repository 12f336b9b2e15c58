fcbt_spec: 1
name: wheel insertion over 20 seeds at the default variation (the target is 0.96)
tree: ../../tasks/wheel_insertion.yaml
world: {variation: default, seeds: {start: 200, count: 20}}
expect:
  success_rate: 0.96
