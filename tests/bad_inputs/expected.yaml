# The bad-input corpus (issue 10): every file here must fail `crux validate` with exit 2 and
# a problem `FILE:LINE:COL: ...MESSAGE...`. `at` is LINE:COL in the file itself, or
# OTHER_FILE:LINE:COL when the problem lives in a file it includes. Trees are checked with
# --task peg_in_hole; task specs as --task FILE; variants as --task peg_in_hole --variant FILE,
# both against trees/peg_insert_mppe.yaml. tests/crux/test_bad_inputs.py runs them. `also` lists
# the other places (LINE:COL) a file with several problems must be reported at in the same run.
trees:
  syntax_unclosed_flow.yaml: {at: "6:16", message: "YAML syntax error: did not find expected ',' or '}' (a flow mapping opened at 5:18)"}
  syntax_bad_indent.yaml: {at: "6:6", message: "YAML syntax error: did not find expected key"}
  tabs.yaml: {at: "3:1", message: "found character that cannot start any token"}
  empty.yaml: {at: "1:1", message: "file is empty"}
  only_comment.yaml: {at: "1:1", message: "file is empty"}
  non_utf8.yaml: {at: "2:18", message: "not UTF-8 text: byte 0xe9"}
  binary_garbage.yaml: {at: "1:1", message: "not UTF-8 text: byte 0xff"}
  python_apply_tag.yaml: {at: "3:18", message: "tag '!!python/object/apply:os.system' is not allowed"}
  python_object_tag.yaml: {at: "2:7", message: "tag '!!python/object:subprocess.Popen' is not allowed"}
  custom_tag.yaml: {at: "3:21", message: "tag '!env' is not allowed"}
  merge_key.yaml: {at: "5:5", message: "merge keys (<<) are not allowed"}
  duplicate_key.yaml: {at: "5:5", message: "duplicate key 'height' (first on line 4)"}
  non_string_key.yaml: {at: "3:13", message: "non-string keys are not allowed"}
  top_level_list.yaml: {at: "1:1", message: "a tree file is a mapping with `root:`, found a list"}
  missing_root.yaml: {at: "1:1", message: "tree file has no `root:` node"}
  unknown_top_key.yaml: {at: "2:1", message: "unknown top-level key 'roots' (did you mean 'root'?)"}
  unknown_node.yaml: {at: "5:9", message: "unknown node type 'relase'"}
  unknown_param.yaml: {at: "3:27", message: "unknown param 'hieght' for 'retreat'"}
  tree_name_escape.yaml: {at: "2:7", message: "`tree` must be letters, digits, '_', '-' or '.' (it names the tree in traces and pages); found the scalar 'pick\\x1b[2Jinsert'"}
  tree_name_path.yaml: {at: "2:7", message: "found the scalar 'my tree/v2'"}
  wrong_type_attempts.yaml: {at: "4:15", message: "param 'attempts': Input should be a valid integer"}
  wrong_type_height.yaml: {at: "3:21", message: "param 'height': Input should be a valid number"}
  huge_force.yaml: {at: "3:22", message: "param 'force': Input should be less than or equal to 70"}
  nan_force.yaml: {at: "3:22", message: "param 'force': Input should be a finite number, got nan"}
  negative_height.yaml: {at: "3:21", message: "param 'height': Input should be greater than 0"}
  negative_timeout.yaml: {at: "4:14", message: "param 'seconds': Input should be greater than 0"}
  retry_two_children.yaml: {at: "5:5", message: "'retry' takes `child` (exactly one node), not `children`"}
  sequence_no_children.yaml: {at: "5:15", message: "'sequence' needs at least one child"}
  node_two_kinds.yaml: {at: "3:3", message: "a node is a mapping with one key, its type; found keys release, retreat"}
  node_is_scalar.yaml: {at: "5:9", message: "found the scalar '42'"}
  unresolved_param.yaml: {at: "3:22", message: "no 'lift' in 'params'"}
  unresolved_task.yaml: {at: "3:23", message: "has no 'forse' in 'task.push_down'"}
  include_missing.yaml: {at: "3:19", message: "no such tree file 'subtrees/no_such_file.yaml'"}
  include_cycle_a.yaml: {at: "include_cycle_b.yaml:3:19", message: "include cycle"}
  include_cycle_b.yaml: {at: "include_cycle_a.yaml:3:19", message: "include cycle"}
  include_self.yaml: {at: "6:25", message: "include cycle"}
  include_bad_subtree.yaml: {at: "duplicate_key.yaml:5:5", message: "duplicate key 'height'"}
  alias_bomb.yaml: {at: "7:4", message: "aliases expand to more than 100000 nodes"}
  recursive_alias.yaml: {at: "2:7", message: "recursive alias"}
  deep_nesting.yaml: {at: "2:1006", message: "exceeded maximum nesting depth"}
  bad_param_decl.yaml: {at: "3:11", message: "param 'height' is declared with the scalar '0.05'"}
  guard_condition_subtree.yaml: {at: "5:7", message: "a guard's condition must be a leaf, found 'subtree'"}
  misspelt_object_detect.yaml: {at: "3:20", message: "'detect' param 'object': no object 'hoel' in task spec"}
  misspelt_object_grasp.yaml: {at: "5:23", message: "no object 'pge'"}
  misspelt_object_via_subtree.yaml: {at: "7:15", message: "no object 'pegg'"}
  misspelt_object_param_default.yaml: {at: "3:21", message: "no object 'hloe'"}
  misspelt_waypoint.yaml: {at: "3:38", message: "has no 'pregarsp' in 'task.waypoints'"}
  misspelt_waypoint_subtree_param.yaml: {at: "8:14", message: "has no 'grap' in 'task.waypoints'"}
  misspelt_camera.yaml: {at: "3:34", message: "'detect' param 'camera': no camera 'wirst'"}
  misspelt_camera_param.yaml: {at: "3:19", message: "no camera 'overveiw'"}
  several_problems.yaml: {at: "5:24", message: "no object 'hoel'", also: ["5:38", "6:35", "7:39", "7:55", "8:17"]}
  # issue 20: YAML 1.1 booleans are not numbers; floats are finite; quaternions have a direction
  bool_yes_attempts.yaml: {at: "4:15", message: "param 'attempts': Input should be a number, not a boolean"}
  bool_on_height.yaml: {at: "3:21", message: "param 'height': Input should be a number, not a boolean"}
  bool_param_default.yaml: {at: "3:20", message: "param 'force' (given as ${params.force}"}
  bool_parallel_threshold.yaml: {at: "4:14", message: "not a boolean"}
  nan_waypoint_param.yaml: {at: "5:15", message: "param 'waypoint.p.1': Input should be a finite number, got nan"}
  inf_wait.yaml: {at: "3:19", message: "param 'seconds': Input should be a finite number, got inf"}
  inf_q_threshold.yaml: {at: "3:42", message: "param 'lambda_success': Input should be a finite number, got inf"}
  nan_set_value.yaml: {at: "3:28", message: "param 'value': Input should be a finite number"}
  zero_quat_param.yaml: {at: "5:15", message: "param 'waypoint.q': Value error, quaternion [0.0, 0.0, 0.0, 0.0] has no direction"}
  tiny_quat_param.yaml: {at: "6:15", message: "has no direction (norm 1.41e-09)"}
  # issue 20: core tags on text that is not what they say; includes outside the project
  tag_int_three.yaml: {at: "4:15", message: "!!int 'three' is not an integer"}
  tag_int_empty.yaml: {at: "3:20", message: "!!int '' is not an integer"}
  tag_bool_maybe.yaml: {at: "3:30", message: "!!bool 'maybe' is not a boolean"}
  tag_float_x.yaml: {at: "3:19", message: "!!float 'x' is not a number"}
  plain_hex_underscore.yaml: {at: "3:20", message: "!!int '0x_' is not an integer"}
  include_absolute.yaml: {at: "3:19", message: "subtree file '/etc/passwd' is an absolute path"}
  include_dotdot_etc.yaml: {at: "4:23", message: "subtree file '../../../../../../../../../../etc/passwd' is outside the project"}
  include_dotdot_sibling.yaml: {at: "3:19", message: "subtree file '../tasks/empty.yaml' is outside the project"}
  include_dotdot_shipped.yaml: {at: "3:19", message: "is outside the project"}
  # issue 20: names are capped, echoes escaped and cut
  huge_node_name.yaml: {at: "4:23", message: "`name` 'rrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrrr'... (200000 characters) is too long"}
  huge_node_type.yaml: {at: "4:9", message: "(21000 characters) is too long: names and keys are at most 100 characters"}
  huge_param_name.yaml: {at: "3:5", message: "(5000 characters) is too long"}
  zero_width_type.yaml: {at: "4:7", message: "unknown node type 'release\\u200b'"}
  zero_width_name.yaml: {at: "3:19", message: "found the scalar 'release\\u200b'"}
  lookalike_param.yaml: {at: "3:13", message: "unknown param 'h\\u0435ight' for 'retreat'"}
  lookalike_param_name.yaml: {at: "3:3", message: "param name 'f\\u043erce' is not an identifier"}
  # strings are not numbers (quoted or !!str); an include names a tree file (.yaml / .yml)
  str_number_height.yaml: {at: "3:21", message: "param 'height': Input should be a number, not a string"}
  tag_str_force.yaml: {at: "3:31", message: "param 'force': Input should be a number, not a string"}
  include_not_yaml.yaml: {at: "3:19", message: "subtree file 'subtrees/pick.txt' is not a tree file"}
  include_nul.yaml: {at: "3:19", message: "subtree file 'subtrees/pick\\x00.yaml' is not a tree file"}
  # issue 22: the critical segment is passed whole; an old leaf param says its new name
  old_segment_param.yaml: {at: "9:5", message: "unknown param 'epsilon' for 'explore_insert': it is now segment.success_epsilon"}
  # issue 29: the BT.CPP control nodes' child counts and params, conditions checked at load
  if_then_else_four_children.yaml: {at: "4:5", message: "'if_then_else' takes at most 3 children, found 4"}
  switch_cases_children.yaml: {at: "5:12", message: "3 cases take 4 children (one per case, the default last), found 3"}
  switch_duplicate_case.yaml: {at: "5:12", message: "param 'cases': Value error, case 1.0 is given twice"}
  condition_unknown_name.yaml: {at: "4:33", message: "param 'code': unknown name 'attempts': a blackboard key is written {attempts}"}
  condition_chained.yaml: {at: "4:24", message: "param 'when': comparisons do not chain: join them with && (at character 13)"}
  condition_attribute.yaml: {at: "4:49", message: "param 'code': unexpected character '.' (at character 7)"}
  retry_minus_one.yaml: {at: "4:15", message: "param 'attempts': Input should be greater than or equal to 1, got -1; or Input should be 'forever'"}
  precondition_otherwise_skipped.yaml: {at: "5:16", message: "param 'otherwise': Input should be 'failure' or 'success', got 'skipped'"}
  # issue 29, item 3: ports remapped, inputs read before they are written
  port_unknown.yaml: {at: "8:17", message: "unknown port 'pos' for 'approach' [at sequence/approach] (did you mean 'pose'?)"}
  port_not_braced.yaml: {at: "4:44", message: "port 'pose' of 'detect' is remapped to 'hole_pose', not a blackboard key in braces"}
  read_before_write.yaml: {at: "7:7", message: "'approach' reads /objects/hole/pose (port 'pose') before it is written on some path [at sequence/approach] (written by sequence/fallback/detect, but not on every path before this read)"}
  read_before_write_remapped.yaml: {at: "4:7", message: "'approach' reads /hole_pose (port 'pose' remapped from /objects/hole/pose) before it is written on some path"}
tasks:
  syntax_error.yaml: {at: "46:11", message: "YAML syntax error: did not find expected ',' or ']' (a flow sequence opened at 44:12)"}
  empty.yaml: {at: "1:1", message: "file is empty"}
  utf16.yaml: {at: "1:1", message: "not UTF-8 text: byte 0xff"}
  top_level_list.yaml: {at: "1:1", message: "must be a mapping"}
  python_tag.yaml: {at: "40:14", message: "tag '!!python/object/apply:os.getpid' is not allowed"}
  duplicate_key.yaml: {at: "40:3", message: "duplicate key 'insert_force' (first on line 39)"}
  unknown_key.yaml: {at: "41:3", message: "unknown key 'critical_segment.max_stpes' (did you mean 'max_steps'?)"}
  wrong_type_steps.yaml: {at: "40:14", message: "'critical_segment.max_steps': Input should be a valid integer"}
  bad_noise_distribution.yaml: {at: "28:25", message: "Input should be 'uniform' or 'gaussian', got 'cauchy'"}
  vector_wrong_length.yaml: {at: "24:22", message: "'objects.hole.search.centre.2' is required"}
  missing_spiral.yaml: {at: "2:1", message: "'spiral' is required"}
  huge_push_force.yaml: {at: "45:10", message: "'push_down.force': Input should be less than or equal to 70"}
  huge_max_force.yaml: {at: "38:14", message: "'critical_segment.max_force': Input should be less than or equal to 200"}
  nan_insert_force.yaml: {at: "39:17", message: "Input should be a finite number, got nan"}
  negative_radius.yaml: {at: "18:50", message: "'objects.peg.search.radius': Input should be greater than 0"}
  unknown_pick_object.yaml: {at: "2:1", message: "demonstration.pick_object 'pegg' is not one of the objects"}
  missing_mesh.yaml: {at: "22:11", message: "object 'hole': no mesh file"}
  missing_robot.yaml: {at: "5:16", message: "fr4.xml': no such file (name the arm's MJCF file"}
  robot_not_mjcf.yaml: {at: "5:16", message: "robot description '/etc/passwd': not an MJCF file (.xml)"}
  robot_xml_not_mjcf.yaml: {at: "5:16", message: "not MJCF: no <mujoco> element at its start"}
  safety_inf_stiffness.yaml: {at: "49:19", message: "'safety.max_stiffness.0': Input should be a finite number"}
  safety_nan_stiffness.yaml: {at: "49:27", message: "'safety.max_stiffness.1': Input should be a finite number"}
  safety_huge_workspace.yaml: {at: "49:21", message: "'safety.workspace.min.0': Input should be greater than or equal to -0.855"}
  safety_inf_workspace.yaml: {at: "49:49", message: "'safety.workspace.max.0': Input should be a finite number"}
  safety_zero_joint_margin.yaml: {at: "49:17", message: "'safety.joint_margin': Input should be greater than or equal to 0.045"}
  safety_huge_watchdog.yaml: {at: "49:21", message: "'safety.watchdog_periods': Input should be less than or equal to 15"}
  safety_bool_max_force.yaml: {at: "49:14", message: "boolean"}
  safety_bool_watchdog.yaml: {at: "49:21", message: "boolean"}
  safety_nan_max_speed.yaml: {at: "49:14", message: "'safety.max_speed': Input should be a finite number"}
  safety_force_above_hardware.yaml: {at: "49:14", message: "'safety.max_force': Input should be less than or equal to 260"}
  scene_config_typo.yaml: {at: "10:12", message: "unknown key 'scene.config.peg_sid' (did you mean 'peg_side'?)"}
  scene_config_typo_lego.yaml: {at: "11:5", message: "unknown key 'scene.config.brick_mas' (did you mean 'brick_mass'?)"}
  scene_config_typo_clutter.yaml: {at: "10:12", message: "unknown key 'scene.config.distractor' (did you mean 'distractors'?)"}
  scene_negative_mass.yaml: {at: "10:25", message: "'scene.config.peg_density': Input should be greater than 0"}
  scene_negative_mass_fan.yaml: {at: "11:17", message: "'scene.config.cover_mass': Input should be greater than 0"}
  scene_negative_mass_shelf.yaml: {at: "10:22", message: "'scene.config.box_mass': Input should be greater than 0"}
  scene_wrong_type.yaml: {at: "10:23", message: "'scene.config.clearance': Input should be a valid number"}
  scene_wrong_type_vector.yaml: {at: "10:22", message: "'scene.config.peg_rgba.3' is required"}
  scene_wrong_type_int.yaml: {at: "10:25", message: "'scene.config.distractors': Input should be a valid integer"}
  scene_unknown_name.yaml: {at: "9:9", message: "unknown scene 'peg_in_hol' (did you mean 'peg_in_hole'?)"}
  mesh_outside_etc.yaml: {at: "23:11", message: "object 'hole': mesh /etc/hostname is outside the task's folder"}
  mesh_outside_relative.yaml: {at: "17:11", message: "object 'peg': mesh"}
  mesh_not_a_mesh.yaml: {at: "17:11", message: "'notes.stl' is not a valid STL mesh"}
  mesh_wrong_extension.yaml: {at: "23:11", message: "'empty.yaml' is not a mesh file"}
  mesh_garbage_ply.yaml: {at: "23:11", message: "'garbage.ply' is not a valid PLY mesh"}
  mesh_short_obj.yaml: {at: "17:11", message: "'two_vertices.obj' is not a valid OBJ mesh"}
  mesh_nan_vertex.yaml: {at: "17:11", message: "'nan_vertex.stl' is not a valid STL mesh: a vertex coordinate that is not a finite number"}
  mesh_dangling_face.yaml: {at: "17:11", message: "'dangling_face.obj' is not a valid OBJ mesh: a face names vertex 4, the file has 3"}
  several_problems.yaml: {at: "10:12", message: "unknown key 'scene.config.brick_mas'", also: ["10:42", "17:11", "23:11", "41:14", "47:3"]}
  # issue 20: booleans, non-finite floats, zero quaternions, bad core tags, long and invisible keys
  bool_true_max_steps.yaml: {at: "40:14", message: "'critical_segment.max_steps': Input should be a number, not a boolean"}
  bool_yes_push_force.yaml: {at: "45:10", message: "'push_down.force': Input should be a number, not a boolean"}
  bool_off_noise.yaml: {at: "28:45", message: "'perception.noise.trans_mm': Input should be a number, not a boolean"}
  nan_waypoint.yaml: {at: "51:14", message: "'waypoints.grasp.p.1': Input should be a finite number, got nan"}
  inf_search_centre.yaml: {at: "24:28", message: "'objects.hole.search.centre.1': Input should be a finite number, got -inf"}
  nan_safe_sphere.yaml: {at: "34:36", message: "'critical_segment.safe_sphere.centre.2': Input should be a finite number"}
  zero_quat_waypoint.yaml: {at: "52:8", message: "'waypoints.grasp.q': Value error, quaternion [0.0, 0.0, 0.0, 0.0] has no direction"}
  zero_quat_flow_waypoint.yaml: {at: "48:51", message: "'waypoints.pregrasp.q': Value error, quaternion"}
  tag_int_three.yaml: {at: "40:14", message: "!!int 'three' is not an integer"}
  tag_float_x.yaml: {at: "42:13", message: "!!float 'x' is not a number"}
  tag_bool_maybe.yaml: {at: "10:12", message: "!!bool 'maybe' is not a boolean"}
  tag_int_empty.yaml: {at: "40:14", message: "!!int '' is not an integer"}
  huge_key.yaml: {at: "45:5", message: "(16000 characters) is too long"}
  zero_width_key.yaml: {at: "46:3", message: "unknown key 'push_down.dura\\u200btion'"}
  # booleans are true/false only; scene.config under the same number rules; no quoted numbers
  bool_fixture_int.yaml: {at: "10:12", message: "'scene.fixture': Input should be true or false (a YAML boolean)"}
  bool_fixture_str.yaml: {at: "10:12", message: "'scene.fixture': Input should be true or false"}
  scene_bool_density.yaml: {at: "9:25", message: "'scene.config.peg_density': Input should be a number, not a boolean"}
  scene_str_clearance.yaml: {at: "9:23", message: "'scene.config.clearance': Input should be a number, not a string"}
  safety_str_max_force.yaml: {at: "49:14", message: "'safety.max_force': Input should be a number, not a string"}
  safety_tag_str_watchdog.yaml: {at: "49:21", message: "'safety.watchdog_periods': Input should be a number, not a string"}
variants:
  syntax_error.yaml: {at: "4:1", message: "YAML syntax error: did not find expected ',' or '}' (a flow mapping opened at 3:12)"}
  python_tag.yaml: {at: "2:7", message: "tag '!!python/object/apply:os.system' is not allowed"}
  unknown_top_key.yaml: {at: "2:1", message: "unknown top-level key 'substitue' (did you mean 'substitute'?)"}
  task_not_mapping.yaml: {at: "2:7", message: "`task` must be a mapping, found the scalar 'peg_in_hole'"}
  substitute_not_mapping.yaml: {at: "3:3", message: "`substitute` maps node path patterns to nodes, found a list"}
  bad_pattern.yaml: {at: "3:3", message: "bad path pattern 'main//seat guarded'"}
  pattern_matches_nothing.yaml: {at: "3:3", message: "matches no node of this tree (did you mean '**/seat/guarded'?)"}
  substitute_unknown_node.yaml: {at: "4:5", message: "unknown node type 'spiral_serch'"}
  unknown_overlay_key.yaml: {at: "4:11", message: "unknown key 'objects.peg.yaw_symetry_deg'"}
  huge_force_overlay.yaml: {at: "3:22", message: "'push_down.force': Input should be less than or equal to 70"}
  missing_mesh.yaml: {at: "4:17", message: "object 'peg': no mesh file"}
  safety_loosen_force.yaml: {at: "4:16", message: "'safety.max_force': 100 is above the task's 60: a variant may tighten"}
  safety_loosen_workspace.yaml: {at: "4:60", message: "'safety.workspace.max.2': z 0.9 m is outside the task's box"}
  safety_loosen_margin.yaml: {at: "3:26", message: "'safety.joint_margin': 0.045 rad is below the task's 0.05"}
  safety_inf_stiffness.yaml: {at: "4:21", message: "'safety.max_stiffness.0': Input should be a finite number"}
  safety_zero_margin.yaml: {at: "4:19", message: "'safety.joint_margin': Input should be greater than or equal to 0.045"}
  safety_bool_max_force.yaml: {at: "4:16", message: "boolean"}
  substitute_root_star.yaml: {at: "3:3", message: "substitution '*' matches the tree's root 'mppe'"}
  substitute_root_globstar.yaml: {at: "3:3", message: "substitution '**' matches the tree's root 'mppe'"}
  substitute_root_name.yaml: {at: "3:3", message: "substitution 'mppe' matches the tree's root 'mppe'"}
  substitute_guard_condition.yaml: {at: "4:5", message: "a guard's condition must be a leaf, found 'sequence'"}
  substitute_guard_condition_decorator.yaml: {at: "4:5", message: "a guard's condition must be a leaf, found 'inverter'"}
  substitute_guard_condition_subtree.yaml: {at: "4:5", message: "a guard's condition must be a leaf, found 'subtree'"}
  scene_config_typo.yaml: {at: "4:30", message: "unknown key 'scene.config.distractor_distanse' (did you mean 'distractor_distance'?)"}
  negative_mass_overlay.yaml: {at: "4:27", message: "'scene.config.peg_density': Input should be greater than 0"}
  mesh_outside.yaml: {at: "4:17", message: "object 'peg': mesh /etc/hostname is outside the task's folder"}
  # issue 20: the same rules in overlays and substitutions
  bool_overlay_force.yaml: {at: "3:22", message: "'push_down.force': Input should be a number, not a boolean"}
  nan_overlay_centre.yaml: {at: "5:31", message: "'objects.peg.search.centre.1': Input should be a finite number, got nan"}
  inf_overlay_velocity.yaml: {at: "3:32", message: "'critical_segment.velocity': Input should be a finite number, got inf"}
  tag_overlay_float.yaml: {at: "3:19", message: "!!float 'x' is not a number"}
  zero_quat_substitute.yaml: {at: "6:17", message: "param 'waypoint.q': Value error, quaternion [0.0, 0.0, 0.0, 0.0] has no direction"}
  bool_substitute.yaml: {at: "4:53", message: "param 'force': Input should be a number, not a boolean"}
  include_absolute_substitute.yaml: {at: "4:21", message: "subtree file '/etc/passwd' is an absolute path"}
  include_dotdot_substitute.yaml: {at: "4:21", message: "is outside the project"}
  zero_width_pattern.yaml: {at: "3:3", message: "bad path pattern '**/pre\\u200bgrasp'"}
  huge_pattern.yaml: {at: "3:5", message: "(16003 characters) is too long"}
  # booleans; scene.config; the whole tree by its children or `*/**`; deleting a section; echoed patterns
  bool_fixture_overlay.yaml: {at: "3:20", message: "'scene.fixture': Input should be true or false"}
  scene_bool_overlay.yaml: {at: "3:30", message: "'scene.config.peg_side': Input should be a number, not a boolean"}
  substitute_root_children.yaml: {at: "3:3", message: "the substitutions replace every child of the tree's root 'mppe'"}
  substitute_root_star_globstar.yaml: {at: "3:3", message: "substitution '*/**' matches the tree's root 'mppe'"}
  delete_scene.yaml: {at: "3:10", message: "'scene': null would delete the task's section"}
  delete_workspace.yaml: {at: "3:23", message: "'safety.workspace': null would delete the task's section"}
  ansi_pattern.yaml: {at: "3:3", message: "bad path pattern '\\x1b[31m**/grasp'"}
  bell_pattern.yaml: {at: "3:3", message: "bad path pattern '**/gr\\x07asp'"}
# Trees naming damaged policies (tests/bad_inputs/policies/), checked from the repository root
# (policy paths are relative to the working directory) with --task peg_in_hole.
policy_trees:
  no_state_dim.yaml: {at: "4:34", message: "no_state_dim.json: no 'state_dim'"}
  huge_header.yaml: {at: "4:34", message: "huge_header.safetensors: header of 1099511627776 bytes"}
  wrong_shape.yaml: {at: "4:34", message: "tensor 'state_mean' has shape [22], but wrong_shape.json implies [21]"}
  bad_json.yaml: {at: "4:34", message: "bad_json.json: not valid JSON"}
  bad_config.yaml: {at: "4:34", message: "bad_config.json: config.hidden: Input should be a valid integer"}
  truncated.yaml: {at: "4:34", message: "truncated.safetensors: tensor 'target_critics.weights.1' runs past the end"}
  damaged_via_param.yaml: {at: "5:21", message: "no_state_dim.json: no 'state_dim'"}
