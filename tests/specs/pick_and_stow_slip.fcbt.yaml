fcbt_spec: 1
name: pick-and-stow picks the block again when it slips from the fingers during the carry (seed 1000; the rate is in docs/results.md)
tree: ../../tasks/pick_and_stow.yaml
world: {variation: default, seeds: [1000], perturb: [slip]}
expect:
  outcome: success
  max_ticks: 400
  leaves_ran: [open the fingers, back to the start view, still holding it after the carry, align over the box, wait for the fingers to open]
max_ticks_per_episode: 400
