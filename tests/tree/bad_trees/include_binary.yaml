# expect: binary.yaml:2:1: not UTF-8 text: byte 0x89 (a binary file, or text in another encoding)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  include: {file: binary.yaml}
