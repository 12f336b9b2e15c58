fcbt_spec: 1
name: pick-and-stow over 20 seeds at the default variation (the target is 0.98)
tree: ../../tasks/pick_and_stow.yaml
world: {variation: default, seeds: {start: 200, count: 20}}
expect:
  success_rate: 0.98
