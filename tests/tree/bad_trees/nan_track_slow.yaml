# expect: nan_track_slow.yaml:5:31: root/track: slow_mm must be a finite number, got nan
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  track: {start: 0, stop: 20, slow_mm: .nan}
