# One grasp of grasp_checked.yaml's: turn the hand about the grasp's axis where told to (for an object that looks
# the same turned so: the same grasp from another side), open the fingers as the demo's were at the approach
# view; a coarse servo on the start view (looking for the object where it does not align), then servos on the
# demo's views down to the approach view, the last one the camera sees the object with depth from, so that an
# object pushed meanwhile is followed. Where the object cannot be followed from the start view (partly hidden
# there, say behind a taller object), the same approach from a nearer view. The descent replayed blind, the
# close copied from the demo. Among several objects of the object's colours, a servo's cold alignment sees only
# the one nearest the demo's placement (look_alikes). When the fingers closed on nothing (the object moved while
# the camera could not see it), let go and back out along the descent; after any failed step, open the fingers,
# return to the start view and fail.
fcbt_tree: 1
params:
  start: 0            # the start view: the demo frame the first servo aligns to
  approach: null      # the last view the camera sees the object with depth from (beyond its minimum range)
  grasp: null         # the demo frame where the fingers close
  held: null          # a demo frame where the demo's fingers hold the object (after the close settled)
  turn_deg: 0         # the turn of the hand about the grasp's axis before the approach (deg)
  nearer: 2           # a nearer view to align from where the start view does not align
  every: 2            # a servo on every that many demo frames between the start and the approach view
  way_steps: 20       # the servos on the way (the nearer view's, the tracks'): FAILURE after that many steps; a
                      # coarse servo that has not aligned by then follows something else than the object
  chroma: 0.08        # the servos' colour check (max_chroma_shift)
  search_back_off_mm: 50.0  # how far the search backs the camera off before its ring (0: it looks only
                            # around where it is, turning)
  search_ring: 6      # the search's ring of views around the backed-off one (scan_views; 0: none)
  approach_mm: 1.5    # the approach servo's thresholds
  approach_deg: 1.0
  descend_tolerance_mm: 1.0
root:
  selector:
    name: grasp, or go back
    children:
      - sequence:
          name: grasp and check
          children:
            # the servos that follow align the view: the turn needs no finer arrival than theirs
            - turn: {frame: "${start}", about: "${grasp}", turn_deg: "${turn_deg}", max_step_deg: 10.0, tolerance_mm: 3.0, tolerance_deg: 1.0, name: "turn the hand ${turn_deg} deg"}
            - gripper: {command: demo_width, frame: "${approach}", name: open the fingers as the demo did}
            - selector:
                name: approach, with fallbacks
                children:
                  - sequence:
                      name: approach from the start view
                      children:
                        - selector:
                            name: coarse alignment, or look for it
                            children:
                              - servo: {frame: "${start}", threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, look_alikes: true, max_chroma_shift: "${chroma}", name: align (start view)}
                              - sequence:
                                  name: look for it, then align on it
                                  children:
                                    - search: {frame: "${start}", turns_deg: [30, -30], back_off_mm: "${search_back_off_mm}", scan_views: "${search_ring}", max_chroma_shift: "${chroma}", name: look for it}
                                    - servo: {frame: "${start}", threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, look_alikes: true, max_chroma_shift: "${chroma}", name: align (where it was found)}
                        # the camera sees the object with depth down to the approach view: servo on the demo's
                        # views on the way, so that an object that moved meanwhile is followed
                        - track:
                            start: ${start}
                            stop: ${approach}
                            between: servo
                            keyframes: computed
                            every: ${every}
                            slow_mm: null
                            servo: {threshold_mm: 5.0, threshold_deg: 2.0, max_steps: "${way_steps}", max_chroma_shift: "${chroma}", look_alikes: true}
                            name: approach on the views the camera sees it in
                  - sequence:
                      name: approach from a nearer view
                      children:
                        # from the start view (the approach above may have failed anywhere on its way), turned
                        # as this grasp is; the servos down to the approach view without the colour check, which
                        # the part of the view hidden by another object fails
                        - replay: {start: "${approach}", stop: "${start}", reference: base, tolerance_mm: 3.0, max_step_deg: 10.0, max_steps: 80, name: back to the start view first}
                        - turn: {frame: "${start}", about: "${grasp}", turn_deg: "${turn_deg}", max_step_deg: 10.0, tolerance_mm: 3.0, tolerance_deg: 1.0, name: "turn the hand ${turn_deg} deg again"}
                        - replay: {start: "${start}", stop: "${nearer}", name: nearer}
                        - servo: {frame: "${nearer}", threshold_mm: 5.0, threshold_deg: 2.0, max_steps: "${way_steps}", lost_ticks: 8, look_alikes: true, name: align (nearer view)}
                        - track:
                            start: ${nearer}
                            stop: ${approach}
                            between: servo
                            keyframes: computed
                            every: ${every}
                            slow_mm: null
                            servo: {threshold_mm: 5.0, threshold_deg: 2.0, max_steps: "${way_steps}", look_alikes: true}
                            name: approach on the nearer views
            - servo: {frame: "${approach}", threshold_mm: "${approach_mm}", threshold_deg: "${approach_deg}", max_chroma_shift: "${chroma}", look_alikes: true, name: align (approach view)}
            - selector:
                name: grasp, or let go and back out
                children:
                  - sequence:
                      name: descend, close and check
                      children:
                        - replay: {start: "${approach}", stop: "${grasp}", tolerance_mm: "${descend_tolerance_mm}", name: descend}
                        - gripper: {command: demo, frame: "${grasp}"}
                        - wait_for_close: {timeout_ticks: 40}
                        - holding: {frame: "${held}", name: do the fingers hold it}
                  - success_is_failure:
                      name: then go back
                      child:
                        sequence:
                          name: let go and back out along the descent
                          children:
                            - gripper: {command: open, name: let go}
                            - wait_for_close: {timeout_ticks: 40, name: wait for the fingers to open}
                            - replay: {start: "${grasp}", stop: "${approach}", tolerance_mm: 3.0, max_steps: 80, name: back out along the descent}
      - success_is_failure:
          name: go back after a miss
          child:
            sequence:
              name: open the fingers and go back to the start view
              children:
                - gripper: {command: open, name: open the fingers}
                - wait_for_close: {timeout_ticks: 40, name: wait for the fingers to open}
                - replay: {start: "${approach}", stop: "${start}", reference: base, tolerance_mm: 3.0, max_step_deg: 10.0, max_steps: 80, name: back to the start view}
