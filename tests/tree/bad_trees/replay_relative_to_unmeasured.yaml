# expect: replay_relative_to_unmeasured.yaml:8:7: root/sequence[2]/replay: no measure leaf keeps a placement under 'box' (measured: block)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - measure: {frame: 0, object: cube_main, key: block}
    - replay: {start: 0, stop: 5, reference: base, relative_to: block}
    - replay: {start: 5, stop: 10, reference: base, relative_to: box}
