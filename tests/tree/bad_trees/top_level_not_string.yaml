# expect: top_level_not_string.yaml:4:1: name must be a string, got {'first': 'grasp'}
# expect: top_level_not_string.yaml:5:1: description must be a string, got ['picks', 'the cube']
fcbt_tree: 1
name: {first: grasp}
description: [picks, the cube]
demo: {dataset: ../../../datasets/grasp}
root:
  wait: {ticks: 1}
