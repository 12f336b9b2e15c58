# expect: defaults_unknown.yaml:5:11: defaults: unknown parameter 'gian' for servo (did you mean 'gain'?)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
defaults:
  servo: {gian: 0.5}
root:
  wait: {ticks: 1}
