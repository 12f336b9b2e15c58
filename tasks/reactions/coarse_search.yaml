# A reusable subtree, included by grasp_attempt.yaml: the coarse alignment on the start view, and where it
# fails, a search for the object (the camera backed off, turned, moved round a ring of views) and the
# alignment where it was found.
fcbt_tree: 1
params:
  start: 0            # the start view: the demo frame aligned to
  chroma: 0.08        # the servos' colour check (max_chroma_shift)
root:
  selector:
    name: coarse alignment, or look for it
    children:
      - include: {file: coarse_align.yaml, params: {start: "${start}", chroma: "${chroma}"}}
      - sequence:
          name: look for it, then align on it
          children:
            - search: {frame: "${start}", turns_deg: [30, -30], max_chroma_shift: "${chroma}", name: look for it}
            - servo: {frame: "${start}", threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, look_alikes: true, max_chroma_shift: "${chroma}", name: align (where it was found)}
