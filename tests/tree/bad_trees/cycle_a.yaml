# not a test on its own: included by include_cycle.yaml
fcbt_tree: 1
root:
  include: {file: cycle_b.yaml}
