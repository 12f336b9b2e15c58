fcbt_spec: 1
name: the grasp tree lifts the block at the default variation
tree: ../../tasks/grasp.yaml
world: {variation: default, seeds: [0, 1]}
expect:
  outcome: success
  max_ticks: 120
  final_alignment_mm: 3.0
  leaves_ran: [align (approach view), wait_for_close, do the fingers hold it, lift]
