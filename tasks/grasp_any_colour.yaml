fcbt_tree: 1
name: grasp_any_colour
world: grasp
description: >
  grasp.yaml without its colour checks, for blocks of other colours than the demo's (the
  generalisation run): the same servos, replays, grasp and checks, but an alignment is not rejected for
  mapping the block onto other colours, so a block tinted away from the demo's red is still
  followed (and a fit that locks onto the table is not caught).
demo: {dataset: ../datasets/grasp, episode: 0}
defaults:
  # the simulated iiwa keeps its tool facing down: servo and replay x, y, z and yaw; the table height
  # is the demo's, so the height is copied from the demo rather than servoed; the block is one flat
  # colour, whose appearance correlation is mostly noise, so FrameAlign's appearance check is off
  servo: {gain: 0.8, max_steps: 40, lost_ticks: 5, axes: [x, y, z, yaw], copy_height: true, min_ncc: null}
  replay: {axes: [x, y, z, yaw]}
  search: {min_ncc: null}
root:
  sequence:
    - focus: {object: cube_main}
    - include:
        file: reactions/grasp_checked.yaml
        params: {approach: 4, grasp: 10, held: 26, second_turn_deg: 90, third_turn_deg: -90, first_search_back_off_mm: 0, first_search_ring: 0, second_search_ring: 6, chroma: null}
        name: grasp the block
    - replay: {start: 10, stop: 30, name: lift}
