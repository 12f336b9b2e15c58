fcbt_tree: 1
name: pick_and_stow_spread
world: pick_and_stow
description: >
  Pick-and-stow from three demos, the block turned 0, +60 and -60 degrees from its nominal yaw (recorded
  with `fcbt record --spread`): align the start view against each demo's, then run pick_and_stow.yaml's
  tree with the demo that needs the least motion to reach.
demo: {dataset: ../datasets/pick_and_stow_spread, episodes: [0, 1, 2]}
root:
  choose_demo:
    frame: 0
    object: cube_main
    min_ncc: null
    max_chroma_shift: 0.08
    name: choose the demo nearest the live view
    child: {include: {file: pick_and_stow.yaml}}
