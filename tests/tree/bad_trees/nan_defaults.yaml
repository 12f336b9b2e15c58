# expect: nan_defaults.yaml:7:11: defaults: gain must be a finite number, got nan
# expect: nan_defaults.yaml:8:12: defaults: tolerance_mm must be a finite number, got inf
# expect: nan_defaults.yaml:9:10: defaults: max_step_mm must be positive, got -4.0
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
defaults:
  servo: {gain: .nan}
  replay: {tolerance_mm: .inf}
  move: {max_step_mm: -4}
root:
  servo: {frame: 3, object: cube_main}
