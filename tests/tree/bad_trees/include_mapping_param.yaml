# expect: servo_body_sub.yaml:5:3: root/include(servo_body_sub.yaml)/servo: gain must be a finite number, got nan
# expect: servo_body_sub.yaml:5:3: root/include(servo_body_sub.yaml)/servo: name must be a string, got [1]
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  include:
    file: servo_body_sub.yaml
    params: {body: {frame: 3, object: cube_main, gain: .nan, name: [1]}}
