# expect: alias_deep.yaml:3:10: nesting deeper than 100 levels (with aliases expanded)
fcbt_tree: 1
shallow: &shallow [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[0]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]
deeper: &deeper [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[*shallow]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]
demo: {dataset: ../../../datasets/grasp}
root:
  move: {translation_mm: *deeper}
