# expect: track_servo_param.yaml:6:33: root/sequence[0]/track: unknown parameter 'gainn' for track servo (did you mean 'gain'?)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - track: {start: 0, servo: {gainn: 0.5}}
