# not a test on its own: a sub-tree included by other files
fcbt_tree: 1
params: {frame: null, object: cube_main}
root:
  sequence:
    - focus: {object: "${object}"}
    - servo:
        frame: ${frame}
        threshold_mm: 2.0
