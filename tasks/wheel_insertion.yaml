fcbt_tree: 1
name: wheel_insertion
world: wheel_insertion
description: >
  The paper's wheel-insertion task: measure where the stand is from the start view (looking for it
  where it is partly out of that view, as a noisy camera cannot measure it there); grasp the wheel
  by its rim (pre-shape the fingers as the demo did, servo on the wheel from the start, along the demo's
  views and finely on the approach view, 0.24 m away: nearer views are inside the minimum range of wrist
  RGB-D cameras such as the SR300's 0.2 m; replay the descent, close, check the hold, grasp again after a
  miss); lift it, carry it to where the demo held it over the stand (moved as the stand was), checking
  that the fingers still hold it (picked again from the start view when it dropped), switch the focus to
  the stand, servo onto its demo view, lower the wheel onto the peg and let go. The demo's hold frames 41-67 are not
  replayed: there the demonstrator's TCP drifts 15 mm while the wheel settles, and commanding that
  drift jams the wheel on the peg.
demo: {dataset: ../datasets/wheel_insertion, episode: 0}
defaults:
  servo: {gain: 0.8, max_steps: 40, lost_ticks: 5, axes: [x, y, z, yaw], copy_height: true, min_ncc: null}
  replay: {axes: [x, y, z, yaw]}
root:
  sequence:
    # the stand is in view from the start: measure how it was moved from the demo's, for the carry
    - selector:
        name: measure the stand
        children:
          - measure: {frame: 0, object: stand_root, key: stand, name: measure the stand (start view)}
          # the stand is at the start view's edge: where it is partly out of view, look for it (back off
          # 5 cm, then around that view, towards where the demo saw it first), keep where it stands and
          # come back to the start view
          - search: {frame: 0, object: stand_root, key: stand, come_back: true, name: look for the stand}
    # grasp the wheel by its rim (the fingers pre-shaped as the demo's at the approach view, 0.24 m away: nearer
    # views are inside the minimum range of wrist RGB-D cameras such as the SR300's 0.2 m), lift it and carry it
    # to where the demo held it over the stand, moved as the stand was measured to be (the stand is placed
    # independently of the wheel), checking the hold; grasped again from the start view after a miss or a drop
    - include:
        file: reactions/carry_checked.yaml
        params: {object: wheel_root, approach: 4, grasp: 11, held: 20, lifted: 31, carried: 38, relative_to: stand, approach_mm: 1.0, approach_deg: 0.5}
        name: pick the wheel and carry it over the stand
    - sequence:
        name: put it on the peg
        children:
          - focus: {object: stand_root}
          # the held wheel hides part of the stand and moves with the camera: the colour check rejects fits on it
          - selector:
              name: align over the stand, looking for it where it does not align
              children:
                - servo: {frame: 38, threshold_mm: 1.5, threshold_deg: 1.0, lost_ticks: 8, max_steps: 60, max_chroma_shift: 0.08, name: align over the stand}
                - sequence:
                    name: look for the stand, then align over it
                    children:
                      - search: {frame: 38, min_ncc: null, max_chroma_shift: 0.08, name: look for the stand over it}
                      - servo: {frame: 38, threshold_mm: 1.5, threshold_deg: 1.0, lost_ticks: 8, max_steps: 60, max_chroma_shift: 0.08, name: align over the stand (where it was found)}
                # a stand pushed during the carry stands partly behind the held wheel, where the demo saw it:
                # the colour check then compares it with the wheel; back over where it was measured, align with
                # the wheel's pixels left out
                - sequence:
                    name: align over the stand, the held wheel left out
                    children:
                      - replay: {start: 31, stop: 38, reference: base, relative_to: stand, tolerance_mm: 3.0, max_steps: 80, name: back over where the stand was measured}
                      - servo: {frame: 38, threshold_mm: 1.5, threshold_deg: 1.0, lost_ticks: 8, max_steps: 60, max_chroma_shift: 0.08, held_object: wheel_root, name: align over the stand (the wheel left out)}
          # the wheel meets the base plate in the last millimetres (the grasp holds it a little lower than
          # the demo's did), so arrival within 3 mm counts
          - replay: {start: 38, stop: 40, tolerance_mm: 3.0, name: lower onto the peg}
          - gripper: {command: demo, frame: 68}
          - wait_for_close: {timeout_ticks: 40, name: wait for the fingers to open}
