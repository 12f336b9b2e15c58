# expect: nan_colour_check.yaml:9:39: root/sequence[0]/servo: max_chroma_shift must be a finite number, got nan
# expect: nan_colour_check.yaml:10:57: root/sequence[1]/measure: min_ncc must be a finite number, got nan
# expect: nan_colour_check.yaml:11:17: root/sequence[1]/measure: max_chroma_shift must be a finite number, got inf
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - servo:
        {frame: 3, object: cube_main, max_chroma_shift: .NaN}
    - measure: {frame: 3, key: cube, object: cube_main, min_ncc: .nan,
                max_chroma_shift: .inf}
