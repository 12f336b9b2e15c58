fcbt_spec: 1
name: the grasp tree over 20 seeds at the wide variation (+-8 cm, +-45 deg)
tree: ../../tasks/grasp.yaml
world: {variation: wide, seeds: {start: 200, count: 20}}
expect:
  success_rate: 0.8
