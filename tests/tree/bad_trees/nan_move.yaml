# expect: nan_move.yaml:7:14: root/sequence[0]/move: translation_mm must be a list of finite numbers, got [0, nan, 10]
# expect: nan_move.yaml:8:14: root/sequence[1]/move: rotation_deg must be a list of finite numbers, got [0, 0, -inf]
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - move: {translation_mm: [0, .nan, 10]}
    - move: {rotation_deg: [0, 0, -.inf]}
