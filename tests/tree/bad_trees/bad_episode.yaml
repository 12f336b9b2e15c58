# expect: bad_episode.yaml:3:8: demo: ../../../datasets/grasp: episode 4 outside 0..0
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp, episode: 4}
root:
  wait: {ticks: 1}
