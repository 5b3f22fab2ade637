# yaml-language-server: $schema=../../schemas/tree.schema.json
tree: mppe_insert
description: Planned insert under a contact guard, spiral search if it fails, then push down.
params:
  target: {description: the object inserted into}
  held: {description: the grasped object}
  preinsert: {description: held object's pose above the target (target frame)}
  insert: {description: held object's pose when inserted (target frame)}
  spiral_xy_stiffness: {default: null, description: "N/m in x, y while spiralling (null: the controller's); a pressed part's friction can hold it still at the default"}
root:
  sequence:
    name: insert
    children:
      - transport: {name: to_preinsert, target: "${params.target}", held: "${params.held}", waypoint: "${params.preinsert}"}
      # in free space: a drifting F/T bias would fake the insert's first contact
      - tare: {name: tare_free}
      - fallback:
          name: seat
          children:
            - guard:
                name: guarded
                condition: {contact_guard: {max_force: "${task.critical_segment.max_force}"}}
                child:
                  planned_insert:
                    target: "${params.target}"
                    held: "${params.held}"
                    waypoint: "${params.insert}"
                    segment: "${task.critical_segment}"
            - spiral_search:
                target: "${params.target}"
                held: "${params.held}"
                waypoint: "${params.insert}"
                force: "${task.spiral.force}"
                pitch: "${task.spiral.pitch}"
                max_radius: "${task.spiral.max_radius}"
                speed: "${task.spiral.speed}"
                seat_travel: "${task.critical_segment.seat_travel}"
                xy_stiffness: "${params.spiral_xy_stiffness}"
      - push_down: {force: "${task.push_down.force}", duration: "${task.push_down.duration}"}
      - release: {name: let_go}
      - retreat: {name: back_off, height: 0.08}
