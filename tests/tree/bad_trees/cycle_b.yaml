# not a test on its own: included by cycle_a.yaml
fcbt_tree: 1
root:
  include: {file: cycle_a.yaml}
