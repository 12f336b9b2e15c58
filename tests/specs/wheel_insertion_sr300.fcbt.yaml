fcbt_spec: 1
name: through the SR300 model the wheel-insertion tree measures the stand from the wider view where the start view cannot (seed 1043)
tree: ../../tasks/wheel_insertion.yaml
world: {variation: default, seeds: [1043], sensor: sr300}
expect:
  outcome: success
  max_ticks: 150
  leaves_ran: [measure the stand (start view), measure the stand (wider view), return to the start view, lower onto the peg]
