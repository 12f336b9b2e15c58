# expect: cycle_b.yaml:4:3: root/sequence[0]/include(cycle_a.yaml)/include(cycle_b.yaml)/include: include cycle: include_cycle.yaml -> cycle_a.yaml -> cycle_b.yaml -> cycle_a.yaml
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - include: {file: cycle_a.yaml}
