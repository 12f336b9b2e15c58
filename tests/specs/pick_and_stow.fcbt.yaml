fcbt_spec: 1
name: pick-and-stow still solves a world it solves today (seed 5000; the rate is in the README)
tree: ../../tasks/pick_and_stow.yaml
world: {variation: default, seeds: [5000]}
expect:
  outcome: success
  max_ticks: 200
  leaves_ran: [align (approach view), do the fingers hold it, still holding it after the carry, align over the box, wait for the fingers to open]
