# not a test on its own: included by include_mapping_param.yaml, its servo's whole body a placeholder
fcbt_tree: 1
params: {body: null}
root:
  servo: ${body}
