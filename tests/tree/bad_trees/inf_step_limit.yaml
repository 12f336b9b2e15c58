# expect: inf_step_limit.yaml:8:44: root/sequence[0]/servo: max_step_mm must be a finite number, got inf
# expect: inf_step_limit.yaml:9:35: root/sequence[1]/replay: max_step_deg must be a finite number, got inf
# expect: inf_step_limit.yaml:10:42: root/sequence[2]/move: max_step_mm must be a finite number, got -inf
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - servo: {frame: 3, object: cube_main, max_step_mm: .inf}
    - replay: {start: 3, stop: 8, max_step_deg: .Inf}
    - move: {translation_mm: [0, 0, 10], max_step_mm: -.inf}
