fcbt_spec: 1
name: the shape-sorter tree inserts the block
tree: ../../tasks/shape_sorter.yaml
world: {variation: default, seeds: [1000]}
expect:
  outcome: success
  max_ticks: 120
  leaves_ran: [align on the sorter (approach view), insert]
