fcbt_tree: 1
name: shape_sorter
world: shape_sorter
description: >
  The paper's shape-sorter task: with the block already in hand, servo onto the sorter's demo views
  (coarse from the start, along the demo's views, then finest on the approach view, 0.22 m above the
  sorter: nearer views are inside the minimum range of wrist RGB-D cameras such as the SR300's 0.2 m),
  lower the block to just above the opening, align there on the colour image alone (against the demo's
  depth), replay the demo's insertion, check on the colour image that the sorter is where the block in its
  opening shows it, and let go; go back up to the approach view and again where the alignment over the opening
  or the check fails. The demo's hold frames 8-34 are not replayed: there the demonstrator's TCP
  drifts while the block settles, and commanding that drift jams the block.
demo: {dataset: ../datasets/shape_sorter, episode: 0}
defaults:
  servo: {gain: 0.8, max_steps: 40, lost_ticks: 5, axes: [x, y, z, yaw], copy_height: true, min_ncc: null}
  replay: {axes: [x, y, z, yaw]}
  search: {min_ncc: null}
root:
  sequence:
    - focus: {object: sorter_root}
    - selector:
        name: align on the sorter, looking for it where it does not align
        children:
          - servo: {frame: 0, threshold_mm: 5.0, threshold_deg: 2.0, name: align on the sorter (start view)}
          # the sorter turned far from the demo's, or at the view's edge: look again with the camera turned,
          # then backed off and around, and align from where it is found
          - sequence:
              name: look for the sorter, then align on it
              children:
                - search: {frame: 0, turns_deg: [30, -30], name: look for the sorter}
                - servo: {frame: 0, threshold_mm: 5.0, threshold_deg: 2.0, name: align on the sorter (where it was found)}
    # the camera sees the sorter with depth down to the approach view: servo on the demo's views on the way, so
    # that a sorter pushed meanwhile is followed
    - track:
        start: 0
        stop: 3
        between: servo
        keyframes: computed
        every: 2
        slow_mm: null
        servo: {threshold_mm: 5.0, threshold_deg: 2.0}
        name: approach on the views the camera sees it in
    # inside the camera's minimum range the live frame has colour alone: align the live image on the demo's
    # depth just above the opening, so that a sorter pushed while the block comes down is followed before the
    # block goes in; where that does not align (the sorter pushed far), go back up to the approach view (the
    # demo's, in the base frame) and align there again; so too where the sorter is not where the block in its
    # opening should show it after the insertion
    - retry:
        attempts: 3
        name: insert, again from the approach view where the sorter moved
        child:
          selector:
            name: insert, or go back up
            children:
              - sequence:
                  name: align and insert
                  children:
                    - servo: {frame: 3, threshold_mm: 0.5, threshold_deg: 0.3, name: align on the sorter (approach view)}
                    - replay: {start: 3, stop: 6, name: lower over the opening}
                    - servo: {frame: 6, threshold_mm: 1.0, threshold_deg: 0.5, live_depth: false, name: align over the opening}
                    - replay: {start: 6, stop: 8, name: insert}
                    # the block in the opening shows the sorter where the demo's did; one pushed meanwhile does not
                    - in_place: {frame: 8, live_depth: false, name: is the block in the opening}
              - success_is_failure:
                  name: then try again
                  child:
                    replay: {start: 6, stop: 3, reference: base, tolerance_mm: 3.0, max_steps: 80, name: back up to the approach view}
    - gripper: {command: demo, frame: 35}
    - wait_for_close: {timeout_ticks: 40, name: wait for the fingers to open}
