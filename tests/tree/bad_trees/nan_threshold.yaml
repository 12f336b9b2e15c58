# expect: nan_threshold.yaml:7:44: root/sequence[0]/servo: threshold_mm must be a finite number, got nan
# expect: nan_threshold.yaml:8:44: root/sequence[1]/servo: threshold_deg must be a finite number, got inf
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - servo: {frame: 3, object: cube_main, threshold_mm: .nan}
    - servo: {frame: 5, object: cube_main, threshold_deg: .inf}
