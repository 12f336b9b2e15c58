fcbt_spec: 1
name: through the SR300 model the grasp tree grasps the block from another side where a tall box beside it stands in the fingers' way (seed 5020; the rate is in docs/results.md)
tree: ../../tasks/grasp.yaml
world: {variation: default, seeds: [5020], sensor: sr300, perturb: [occluder]}
expect:
  outcome: success
  max_ticks: 400
  leaves_ran: [align (nearer view), turn the hand -90 deg, do the fingers hold it, lift]
