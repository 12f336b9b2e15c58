# expect: many_errors.yaml:9:15: root/sequence[0]/servo: frame 31 outside demo (0..30)
# expect: many_errors.yaml:10:15: root/sequence[1]/focus: object 'cube' is not in the demo's masks (objects: cube_main)
# expect: many_errors.yaml:11:7: root/sequence[2]/wiat: unknown node type 'wiat' (did you mean 'wait'?)
# expect: many_errors.yaml:12:7: root/sequence[3]/replay: missing parameter 'stop' for replay
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - servo: {frame: 31, object: cube_main}
    - focus: {object: cube}
    - wiat: {ticks: 3}
    - replay: {start: 2}
