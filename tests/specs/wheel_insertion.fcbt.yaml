fcbt_spec: 1
name: the wheel-insertion tree puts the wheel on the peg (seed 1000; the rate is in the README)
tree: ../../tasks/wheel_insertion.yaml
world: {variation: default, seeds: [1000]}
expect:
  outcome: success
  max_ticks: 200
  leaves_ran: [measure the stand (start view), align (approach view), do the fingers hold it, still holding it after the carry, align over the stand, lower onto the peg]
