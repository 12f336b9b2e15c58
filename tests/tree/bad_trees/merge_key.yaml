# expect: merge_key.yaml:8:9: merge keys (<<) are not supported; defaults: gives leaf types shared parameters
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
shared: &careful {gain: 0.5, max_step_mm: 5}
root:
  sequence:
    - servo:
        <<: *careful
        frame: 3
