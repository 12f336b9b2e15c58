fcbt_spec: 1
name: through the SR300 model the wheel-insertion tree looks for the stand where the start view cannot measure it (seed 1043)
tree: ../../tasks/wheel_insertion.yaml
world: {variation: default, seeds: [1043], sensor: sr300}
expect:
  outcome: success
  max_ticks: 150
  leaves_ran: [measure the stand (start view), look for the stand, lower onto the peg]
