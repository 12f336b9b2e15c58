# expect: inf_seconds.yaml:7:14: root/sequence[0]/wait: seconds must be a finite number, got inf
# expect: inf_seconds.yaml:9:9: root/sequence[1]/timeout: seconds must be a finite number, got nan
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - wait: {seconds: .inf}
    - timeout:
        seconds: .nan
        child: {wait: {ticks: 1}}
