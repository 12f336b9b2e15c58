# expect: bool_number.yaml:7:42: demo: episode must be a non-negative integer, got false
# expect: bool_number.yaml:10:14: root/sequence[0]/wait: ticks must be an integer or null, got true
# expect: bool_number.yaml:11:44: root/sequence[1]/servo: gain must be a number, got true
# expect: bool_number.yaml:12:14: root/sequence[2]/move: translation_mm must be a list of numbers, got [0, false, 10]
# expect: bool_number.yaml:13:15: root/sequence[3]/retry: attempts must be an integer, got false
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp, episode: false}
root:
  sequence:
    - wait: {ticks: true}
    - servo: {frame: 3, object: cube_main, gain: yes}
    - move: {translation_mm: [0, no, 10]}
    - retry: {attempts: off, child: {wait: {ticks: 1}}}
