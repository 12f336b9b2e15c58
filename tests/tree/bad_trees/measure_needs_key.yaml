# expect: measure_needs_key.yaml:6:7: root/sequence[0]/measure: missing parameter 'key' for measure
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - measure: {frame: 0, object: cube_main}
