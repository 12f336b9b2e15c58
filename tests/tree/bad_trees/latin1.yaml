# expect: latin1.yaml:3:38: not UTF-8 text: byte 0xe9 (a binary file, or text in another encoding)
fcbt_tree: 1
description: grasp the cube, then café
demo: {dataset: ../../../datasets/grasp}
root:
  wait: {ticks: 1}
