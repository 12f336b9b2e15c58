fcbt_tree: 1
name: localise
world: localise
description: >
  The paper's localisation experiment: from a start up to 8 cm and 15 degrees away, servo the wrist
  camera back to the demonstrated reference view of the textured plate (demo frame 14, where the expert ended).
demo: {dataset: ../datasets/localise, episode: 0}
root:
  sequence:
    - focus: {object: plate_main}
    - servo:
        frame: 14
        name: back to the reference view
        axes: [x, y, z, yaw]
        gain: 0.8
        threshold_mm: 0.3
        threshold_deg: 0.15
        max_steps: 40
        # a real camera's estimate scatters: done only when three in a row are under the thresholds
        settle_ticks: 3
