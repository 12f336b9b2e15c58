# expect: replay_relative_to_needs_base.yaml:7:35: root/sequence[1]/replay: relative_to needs reference: base
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - measure: {frame: 0, object: cube_main, key: block}
    - replay: {start: 0, stop: 5, relative_to: block}
