fcbt_tree: 1
name: grasp
world: grasp
description: >
  Grasp the block and lift it, and try again when the grasp misses. Servo coarsely onto the block as the
  demo saw it from the start pose (looking for it, turning the camera, where that alignment fails), then
  servo along the demo's views down to the approach view (the block 0.22 m away, beyond the minimum
  range of wrist RGB-D cameras such as the SR300's 0.2 m), so that a block pushed meanwhile is followed;
  where that fails (the block partly hidden from the start view), the same from a nearer view. Replay the
  descent, close as the demo did, wait for the fingers and check that they hold the block. When they do
  not (it moved while the camera could not see it), let go, back out, return to the start view and grasp
  again; then lift. Every servo checks colour: the block is one flat colour, and a fit that
  locks onto the table's grain maps it onto wood.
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
    # the block looks the same turned by a quarter: a grasp after a miss turns the hand, where something may stand
    # in the way of the demo's fingers
    - include:
        file: reactions/grasp_checked.yaml
        params: {approach: 4, grasp: 10, held: 26, second_turn_deg: 90, third_turn_deg: -90, first_search_back_off_mm: 0, first_search_ring: 0, second_search_ring: 6}
        name: grasp the block
    - replay: {start: 10, stop: 30, name: lift}
