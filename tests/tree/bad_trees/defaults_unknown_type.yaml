# expect: defaults_unknown_type.yaml:5:3: defaults: defaults for unknown leaf type 'sero' (did you mean 'servo'?)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
defaults:
  sero: {gain: 0.5}
root:
  wait: {ticks: 1}
