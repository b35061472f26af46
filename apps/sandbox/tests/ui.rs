//! The inspector driven as a user would, without a display (egui_kittest).

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sandbox::app::session::{Autosave, Session};
use sandbox::app::ui::SandboxUi;

fn wall(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/walls")
        .join(name)
}

/// The window's contents in a harness of `size` points, one frame run; `step_dt` is the
/// harness clock's step (kittest's default when `None`).
fn window(ui: SandboxUi, size: egui::Vec2, step_dt: Option<f32>) -> Harness<'static, SandboxUi> {
    let mut builder = Harness::builder().with_size(size);
    if let Some(dt) = step_dt {
        builder = builder.with_step_dt(dt);
    }
    let mut h = builder.build_ui_state(|ui, state: &mut SandboxUi| state.show(ui, None), ui);
    h.run();
    h
}

/// A paused session on a wall file.
fn paused(path: &Path) -> Session {
    let mut session = Session::open(path, 1).unwrap();
    session.playing = false;
    session
}

fn harness(file: &str) -> Harness<'static, SandboxUi> {
    harness_sized(file, egui::Vec2::new(1280.0, 900.0))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stick-solo-ui-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn click_in_view(h: &mut Harness<'static, SandboxUi>, at: egui::Pos2) {
    h.hover_at(at);
    h.run();
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
        h.run();
    }
}

#[test]
fn changing_the_link_count_rebuilds_the_body() {
    let mut h = harness("worm.ron");
    let links = |h: &Harness<'_, SandboxUi>| {
        h.state().session.world.agents()[0].body().limbs[0]
            .chain
            .len()
    };
    let before = links(&h);
    h.get_by_label("+ link").click();
    h.run();
    assert_eq!(links(&h), before + 1);
    let agents::BodySpec::Worm { links: spec } = &h.state().session.world.scenario().agents[0].body
    else {
        panic!("a worm")
    };
    assert_eq!(spec.len(), before + 1, "the wall file's body follows");
    h.get_by_label("- link").click();
    h.run();
    h.get_by_label("- link").click();
    h.run();
    assert_eq!(links(&h), before - 1);
}

#[test]
fn switching_the_solver_takes_effect() {
    let mut h = harness("two-arm.ron");
    assert_ne!(
        h.state().session.world.agents()[0].solver(),
        ik::Solver::Ccd
    );
    h.get_by_label("CCD").click();
    h.run();
    assert_eq!(
        h.state().session.world.agents()[0].solver(),
        ik::Solver::Ccd
    );
    assert_eq!(
        h.state().session.world.scenario().agents[0].solver,
        ik::Solver::Ccd
    );
}

#[test]
fn dragging_energy_sets_it_and_a_tired_climber_rests() {
    let mut h = harness("two-arm.ron");
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "energy")
        .set_value_accesskit(3.0);
    h.run();
    let e = h.state().session.world.agents()[0].energy();
    assert!((e - 3.0).abs() < 1e-3, "energy is {e}");
    // Let it climb: at this energy it must rest soon.
    h.state_mut().session.playing = true;
    for _ in 0..600 {
        h.step();
        if h.state().session.world.agents()[0].stats().rests > 0 {
            break;
        }
    }
    assert!(
        h.state().session.world.agents()[0].stats().rests > 0,
        "it rested"
    );
}

#[test]
fn adding_a_hold_with_the_mouse_grows_the_roadmap_and_undo_takes_it_back() {
    let mut h = harness("two-arm.ron");
    let count = |h: &Harness<'_, SandboxUi>| h.state().session.world.roadmap().milestone_count();
    let holds = |h: &Harness<'_, SandboxUi>| h.state().session.world.scenario().holds.len();
    let (m0, h0) = (count(&h), holds(&h));
    h.get_by_label("Add hold").click();
    h.run();
    let rect = h.state().canvas.view_rect;
    let at = rect.center() + egui::vec2(13.0, -17.0);
    let world_at = {
        let s = h.state();
        let r = s.canvas.view_rect;
        s.canvas.camera.screen_to_world(
            glam::Vec2::new(at.x - r.min.x, at.y - r.min.y),
            [r.width(), r.height()],
        )
    };
    click_in_view(&mut h, at);
    assert_eq!(count(&h), m0 + 1, "a milestone was added");
    assert_eq!(holds(&h), h0 + 1);
    let new = *h.state().session.world.scenario().holds.last().unwrap();
    assert!((new.pos.0 - world_at.x).abs() < 0.5 && (new.pos.1 - world_at.y).abs() < 0.5);
    let id = h.state().session.world.hold_milestone(h0).unwrap();
    assert!(
        !h.state().session.world.roadmap().neighbors(id).is_empty(),
        "it is connected"
    );
    assert!(h.state().session.is_dirty());
    h.get_by_label("Undo").click();
    h.run();
    assert_eq!(holds(&h), h0);
    h.get_by_label("Redo").click();
    h.run();
    assert_eq!(holds(&h), h0 + 1);
}

#[test]
fn saving_and_reopening_a_wall_keeps_the_edit() {
    let mut h = harness("default.ron");
    let path = scratch("saved.ron");
    add_hold(&mut h, (1.25, 2.5));
    assert!(h.state().session.is_dirty());
    h.state_mut().path_text = path.display().to_string();
    h.get_by_label("Save").click();
    h.run();
    assert!(!h.state().session.is_dirty());
    let saved = agents::Scenario::load(&path).unwrap();
    assert_eq!(&saved, h.state().session.world.scenario());
    // Edit again, then reopen the saved file: the unsaved edit is gone, the saved one kept.
    add_hold(&mut h, (-3.0, 4.0));
    h.get_by_label("Open").click();
    h.run();
    // It asks before the unsaved edit goes.
    h.get_by_label("Discard edits").click();
    h.run();
    assert_eq!(h.state().session.world.scenario(), &saved);
    assert!(has_hold(&h, (1.25, 2.5)));
}

#[test]
fn a_broken_file_opens_as_an_error_message() {
    let mut h = harness("default.ron");
    let before = h.state().session.world.scenario().clone();
    let path = scratch("broken.ron");
    std::fs::write(
        &path,
        "(\n    version: 1,\n    name: \"oops\",\n    holds: [(pos: (0, 0)),\n",
    )
    .unwrap();
    h.state_mut().path_text = path.display().to_string();
    h.get_by_label("Open").click();
    h.run();
    let status = h.state().session.status.clone().unwrap();
    assert!(status.error);
    assert!(status.text.contains("broken.ron"), "{}", status.text);
    assert_eq!(
        h.state().session.world.scenario(),
        &before,
        "the open wall stays"
    );
    // The message is on screen.
    let _ = h.get_by_label_contains("broken.ron");
}

#[test]
fn shortcuts_play_step_and_open_the_help() {
    let mut h = harness("default.ron");
    assert!(!h.state().session.playing);
    h.key_press(egui::Key::Space);
    h.run();
    assert!(h.state().session.playing);
    h.key_press(egui::Key::Period);
    h.run();
    assert!(!h.state().session.playing);
    let t = h.state().session.world.ticks();
    h.key_press(egui::Key::Period);
    h.run();
    assert_eq!(h.state().session.world.ticks(), t + 1);
    h.key_press(egui::Key::H);
    h.run();
    assert!(h.state().help_open);
    let _ = h.get_by_label("play / pause");
}

#[test]
fn drawing_a_circle_obstacle_with_the_mouse_cuts_roadmap_edges() {
    let mut h = harness("two-arm.ron");
    let edges = |h: &Harness<'_, SandboxUi>| h.state().session.world.roadmap().edge_count();
    let before = edges(&h);
    h.get_by_label("Draw circle").click();
    h.run();
    let c = h.state().canvas.view_rect.center() + egui::vec2(-120.0, 60.0);
    h.drag_at(c);
    h.run();
    for k in 1..=6 {
        h.hover_at(c + egui::vec2(5.0 * k as f32, 0.0));
        h.run();
    }
    h.drop_at(c + egui::vec2(30.0, 0.0));
    h.run();
    let s = h.state();
    assert_eq!(
        s.session.world.scenario().obstacles.len(),
        1,
        "{:?}",
        s.session.status
    );
    let agents::ObstacleSpec::Circle { radius, .. } = s.session.world.scenario().obstacles[0]
    else {
        panic!("a circle")
    };
    let k = s
        .canvas
        .camera
        .pixels_per_unit([s.canvas.view_rect.width(), s.canvas.view_rect.height()]);
    assert!(
        (radius - 30.0 / k).abs() < 0.5,
        "radius {radius} for 30 px at {k} px per unit"
    );
    let _ = s;
    assert!(edges(&h) < before, "edges through the circle are gone");
    // Drag it elsewhere with the select tool: it moves, and the wall stays valid.
    h.get_by_label("Select / move").click();
    h.run();
    let centre = h.state().session.world.scenario().obstacles[0];
    h.drag_at(c);
    h.run();
    h.hover_at(c + egui::vec2(0.0, -40.0));
    h.run();
    h.drop_at(c + egui::vec2(0.0, -40.0));
    h.run();
    assert_ne!(
        h.state().session.world.scenario().obstacles[0],
        centre,
        "it moved"
    );
    agents::Scenario::from_ron(
        &h.state().session.world.scenario().to_ron().unwrap(),
        "x.ron",
    )
    .unwrap();
}

#[test]
fn an_autosave_is_written_and_can_be_restored() {
    let path = scratch("autosave.ron");
    let _ = std::fs::remove_file(&path);
    let mut session = Session::open(&wall("default.ron"), 1).unwrap();
    session.playing = false;
    session.autosave_path = Some(path.clone());
    assert!(
        !session.autosave(std::time::Instant::now()),
        "nothing to save before an edit"
    );
    session.edit(|w| {
        w.add_hold(agents::HoldSpec {
            pos: (5.5, 6.5),
            kind: agents::HoldKind::Normal,
        })
    });
    assert!(session.autosave(std::time::Instant::now()));
    let saved = agents::Scenario::load(&path).unwrap();
    assert_eq!(&saved, session.world.scenario());
    // A new window on the original file offers the autosave back.
    let mut ui = SandboxUi::new(Session::open(&wall("default.ron"), 1).unwrap());
    ui.autosave_offer = Autosave::read(&path);
    let mut h = window(ui, egui::Vec2::new(1280.0, 900.0), None);
    h.get_by_label("Restore autosave").click();
    h.run();
    assert_eq!(h.state().session.world.scenario(), &saved);
    assert!(h.state().session.is_dirty(), "restored but not yet saved");
    assert!(h.state().autosave_offer.is_none());
}

#[test]
fn without_an_audio_device_it_says_so_once() {
    let session = Session::open(&wall("default.ron"), 1).unwrap();
    let ui = SandboxUi::new(session).with_audio(sandbox::app::sound::Audio::silent(
        "no audio device (test); running silently",
    ));
    let mut h = window(ui, egui::Vec2::new(1280.0, 900.0), None);
    let status = h.state().session.status.clone().unwrap();
    assert!(status.text.contains("no audio device"), "{}", status.text);
    assert!(!h.state().audio.is_audible());
    h.state_mut().session.status = None;
    h.run();
    assert!(h.state().session.status.is_none(), "said once");
}

fn slider_value(h: &Harness<'static, SandboxUi>, label: &str) -> f64 {
    use egui_kittest::kittest::NodeT;
    h.get_by_role_and_label(egui::accesskit::Role::Slider, label)
        .accesskit_node()
        .numeric_value()
        .unwrap()
}

#[test]
fn wind_applies_live_and_restart_settings_wait_for_apply() {
    let mut h = harness("two-arm-obstacles.ron");
    let slider = egui::accesskit::Role::Slider;
    h.get_by_role_and_label(slider, "wind strength")
        .set_value_accesskit(1.25);
    h.run();
    h.run();
    let wind = h.state().session.world.scenario().wind;
    assert!(
        (wind.strength - 1.25).abs() < 1e-6,
        "the wind is set: {wind:?}"
    );
    let shown = slider_value(&h, "wind strength");
    assert!(
        (shown - 1.25).abs() < 1e-6,
        "the slider keeps showing it: {shown}"
    );

    let before = h.state().session.world.scenario().obstacles.clone();
    assert!(!before.is_empty());
    h.get_by_role_and_label(slider, "obstacle margin")
        .set_value_accesskit(2.5);
    h.run();
    h.run();
    assert_eq!(
        h.state().session.world.scenario().obstacles,
        before,
        "not until applied"
    );
    let shown = slider_value(&h, "obstacle margin");
    assert!(
        (shown - 2.5).abs() < 1e-6,
        "the slider keeps the pending value: {shown}"
    );
    h.get_by_label("Apply and restart").click();
    h.run();
    let after = &h.state().session.world.scenario().obstacles;
    assert!(
        after.iter().all(|o| (o.margin() - 2.5).abs() < 1e-6),
        "{after:?}"
    );
    assert!(
        (h.state().session.world.scenario().wind.strength - 1.25).abs() < 1e-6,
        "the wind survives the restart"
    );
}

/// A harness on a copy of a shipped wall in a scratch folder (so saves may overwrite it),
/// with `header` put above the wall.
fn harness_on_copy(file: &str, copy: &str, header: &str) -> (Harness<'static, SandboxUi>, PathBuf) {
    let path = scratch(copy);
    let text = std::fs::read_to_string(wall(file)).unwrap();
    std::fs::write(&path, format!("{header}{text}")).unwrap();
    let h = window(
        SandboxUi::new(paused(&path)),
        egui::Vec2::new(1280.0, 900.0),
        None,
    );
    (h, path)
}

fn add_hold(h: &mut Harness<'static, SandboxUi>, pos: (f32, f32)) {
    h.state_mut().session.edit(|w| {
        w.add_hold(agents::HoldSpec {
            pos,
            kind: agents::HoldKind::Normal,
        })
    });
    h.run();
}

fn has_hold(h: &Harness<'static, SandboxUi>, pos: (f32, f32)) -> bool {
    h.state()
        .session
        .world
        .scenario()
        .holds
        .iter()
        .any(|x| x.pos == pos)
}

#[test]
fn opening_another_wall_with_unsaved_edits_asks_first() {
    let (mut h, path) = harness_on_copy("default.ron", "asks.ron", "");
    add_hold(&mut h, (2.25, 3.5));
    h.state_mut().path_text = wall("two-arm.ron").display().to_string();
    h.get_by_label("Open").click();
    h.run();
    // Nothing changed yet: the question is on screen.
    assert!(has_hold(&h, (2.25, 3.5)));
    let _ = h.get_by_label_contains("edits that are not saved");
    h.get_by_label("Cancel").click();
    h.run();
    assert!(has_hold(&h, (2.25, 3.5)) && h.state().session.is_dirty());
    assert!(h.state().confirm.is_none());
    // "Save first" keeps the edit in its file, then opens the other wall.
    h.get_by_label("Open").click();
    h.run();
    h.get_by_label("Save first").click();
    h.run();
    assert_eq!(h.state().session.world.scenario().name, "two-arm");
    let saved = agents::Scenario::load(&path).unwrap();
    assert!(saved.holds.iter().any(|x| x.pos == (2.25, 3.5)));
    // A wall without edits opens at once.
    h.state_mut().path_text = path.display().to_string();
    h.get_by_label("Open").click();
    h.run();
    assert!(h.state().confirm.is_none());
    assert!(has_hold(&h, (2.25, 3.5)));
}

#[test]
fn save_after_a_failed_open_keeps_the_last_good_path() {
    let (mut h, good) = harness_on_copy("default.ron", "good.ron", "");
    let broken = scratch("broken-open.ron");
    let broken_text = "(\n    version: 1,\n    name: \"oops\",\n";
    std::fs::write(&broken, broken_text).unwrap();
    h.state_mut().path_text = broken.display().to_string();
    h.get_by_label("Open").click();
    h.run();
    assert!(h.state().session.status.as_ref().unwrap().error);
    assert_eq!(h.state().path_text, good.display().to_string());
    add_hold(&mut h, (1.5, -2.5));
    h.get_by_label("Save").click();
    h.run();
    assert_eq!(
        std::fs::read_to_string(&broken).unwrap(),
        broken_text,
        "the broken file is untouched"
    );
    let saved = agents::Scenario::load(&good).unwrap();
    assert!(saved.holds.iter().any(|x| x.pos == (1.5, -2.5)));
}

#[test]
fn restoring_an_autosave_saves_to_the_file_the_edits_came_from() {
    let header = "// My wall, by hand.\n";
    let (mut h, origin) = harness_on_copy("default.ron", "origin.ron", header);
    let autosave = scratch("autosave-origin.ron");
    add_hold(&mut h, (4.5, 5.5));
    h.state_mut().session.autosave_path = Some(autosave.clone());
    assert!(h.state_mut().session.autosave(std::time::Instant::now()));
    // A new window on another wall offers it back; restoring targets the first file.
    let mut ui = SandboxUi::new(Session::open(&wall("two-arm.ron"), 1).unwrap());
    ui.session.playing = false;
    ui.autosave_offer = Autosave::read(&autosave);
    let offer = ui.autosave_offer.clone().unwrap();
    assert_eq!(
        offer.origin.as_deref(),
        Some(std::path::absolute(&origin).unwrap().as_path())
    );
    let mut h = window(ui, egui::Vec2::new(1280.0, 900.0), None);
    h.get_by_label("Restore autosave").click();
    h.run();
    assert!(has_hold(&h, (4.5, 5.5)));
    assert_eq!(
        h.state().path_text,
        std::path::absolute(&origin).unwrap().display().to_string()
    );
    h.get_by_label("Save").click();
    h.run();
    let text = std::fs::read_to_string(&origin).unwrap();
    assert!(text.starts_with(header), "{text}");
    assert!(
        agents::Scenario::load(&origin)
            .unwrap()
            .holds
            .iter()
            .any(|x| x.pos == (4.5, 5.5))
    );
}

#[test]
fn a_failed_save_leaves_the_old_file_intact() {
    let (mut h, path) = harness_on_copy("default.ron", "kept.ron", "");
    let before = std::fs::read_to_string(&path).unwrap();
    // The temporary file beside it cannot be written: a folder has its name.
    let mut tmp = path.clone().into_os_string();
    tmp.push(".tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    add_hold(&mut h, (-6.5, 7.5));
    h.get_by_label("Save").click();
    h.run();
    let status = h.state().session.status.clone().unwrap();
    assert!(
        status.error && status.text.contains("kept.ron"),
        "{}",
        status.text
    );
    assert_eq!(std::fs::read_to_string(&path).unwrap(), before);
    assert!(h.state().session.is_dirty(), "the edit is still unsaved");
    std::fs::remove_dir(&tmp).unwrap();
}

#[test]
fn comments_at_the_head_of_a_file_survive_a_save() {
    let header = "// Our bouldering wall.\n// Holds set on 2026-12-01.\n";
    let (mut h, path) = harness_on_copy("two-arm.ron", "commented.ron", header);
    add_hold(&mut h, (10.5, 0.5));
    h.get_by_label("Save").click();
    h.run();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with(header), "{text}");
    assert!(!h.state().session.is_dirty());
}

#[test]
fn quitting_with_unsaved_edits_asks_first() {
    let (mut h, _) = harness_on_copy("default.ron", "quit.ron", "");
    assert!(
        h.state_mut().request_quit(),
        "nothing to lose: it may close"
    );
    add_hold(&mut h, (3.5, 3.5));
    assert!(!h.state_mut().request_quit());
    h.run();
    let _ = h.get_by_label_contains("Quit and lose them?");
    h.get_by_label("Cancel").click();
    h.run();
    assert!(!h.state().quit_now);
    assert!(!h.state_mut().request_quit());
    h.run();
    h.get_by_label("Discard edits").click();
    h.run();
    assert!(h.state().quit_now);
    assert!(h.state_mut().request_quit());
}

#[test]
fn a_failure_message_goes_at_the_next_action_that_works_or_after_a_while() {
    let mut h = harness("default.ron");
    let finish = h.state().session.world.finish().index();
    // Removing the finish is refused, with the reason on the status line.
    h.state_mut().session.edit(|w| w.remove_hold(finish));
    h.run();
    let status = h.state().session.status.clone().unwrap();
    assert!(status.error);
    let _ = h.get_by_label(&status.text);
    // The next edit that works clears it.
    add_hold(&mut h, (7.5, -7.5));
    assert!(h.state().session.status.is_none());
    // An old message is no longer shown.
    h.state_mut().session.say("an old message", false);
    h.run();
    let _ = h.get_by_label("an old message");
    let old = std::time::Instant::now()
        .checked_sub(std::time::Duration::from_secs(20))
        .unwrap();
    h.state_mut().session.status.as_mut().unwrap().at = old;
    h.run();
    assert!(h.query_by_label("an old message").is_none());
}

#[test]
fn moving_the_finish_says_so_and_errors_print_one_decimal() {
    let mut h = harness("default.ron");
    let finish = h.state().session.world.finish().index();
    let other = (0..h.state().session.world.scenario().holds.len())
        .find(|&i| i != finish)
        .unwrap();
    h.state_mut().canvas.selection = sandbox::app::ui::Selection::Hold(other);
    h.run();
    h.get_by_label("finish").click();
    h.run();
    let text = h.state().session.status.clone().unwrap().text;
    assert!(
        text.contains(&format!(
            "the finish moved from hold {finish} to hold {other}"
        )),
        "{text}"
    );
    // A refused obstacle names the hold it would cover at one decimal.
    let hold = h.state().session.world.scenario().holds[other].pos;
    let covering = agents::ObstacleSpec::Circle {
        center: (hold.0 + 0.123_456, hold.1),
        radius: 2.0,
        margin: 0.0,
    };
    h.state_mut().session.edit(|w| w.add_obstacle(covering));
    let text = h.state().session.status.clone().unwrap().text;
    assert!(
        text.contains(&format!("at ({:.1}, {:.1})", hold.0, hold.1)),
        "{text}"
    );
}

#[test]
fn a_refused_restart_setting_snaps_back_to_the_one_in_force() {
    let mut h = harness("two-arm.ron");
    let before = slider_value(&h, "max edge");
    let slider = egui::accesskit::Role::Slider;
    // Edges of at most 1 leave no route: refused.
    h.get_by_role_and_label(slider, "max edge")
        .set_value_accesskit(1.0);
    h.run();
    h.get_by_label("Apply and restart").click();
    h.run();
    h.run();
    assert!(h.state().session.status.as_ref().unwrap().error);
    let shown = slider_value(&h, "max edge");
    assert!(
        (shown - before).abs() < 1e-6,
        "shows {shown}, in force {before}"
    );
}

#[test]
fn drawn_obstacles_take_the_margin_the_environment_panel_shows() {
    let mut h = harness("default.ron");
    let n = h.state().session.world.scenario().obstacles.len();
    let slider = egui::accesskit::Role::Slider;
    h.get_by_role_and_label(slider, "obstacle margin")
        .set_value_accesskit(3.5);
    h.run();
    h.run();
    // Draw a circle in an empty corner of the view.
    h.state_mut().canvas.tool = sandbox::app::ui::Tool::Circle;
    h.run();
    let view = h.state().canvas.view_rect;
    let at = view.left_top() + egui::vec2(60.0, 60.0);
    h.drag_at(at);
    h.run();
    h.hover_at(at + egui::vec2(15.0, 0.0));
    h.run();
    h.drop_at(at + egui::vec2(15.0, 0.0));
    h.run();
    let obstacles = &h.state().session.world.scenario().obstacles;
    assert_eq!(obstacles.len(), n + 1, "{:?}", h.state().session.status);
    assert!((obstacles[n].margin() - 3.5).abs() < 1e-6, "{obstacles:?}");
}

#[test]
fn a_link_length_can_be_dragged() {
    let mut h = harness("closed-form-2link.ron");
    let before = h.state().session.world.agents()[0].spec().body.clone();
    let spin = egui::accesskit::Role::SpinButton;
    // The first link's length field.
    let value = |h: &Harness<'static, SandboxUi>| {
        use egui_kittest::kittest::NodeT;
        let n = h.get_by_role_and_label(spin, "0:");
        (n.accesskit_node().numeric_value().unwrap(), n.rect())
    };
    let (start, field) = value(&h);
    h.drag_at(field.center());
    h.run();
    for k in 1..=5 {
        h.hover_at(field.center() + egui::vec2(8.0 * k as f32, 0.0));
        h.run();
    }
    // While dragging, the field shows the new length (not re-read from the body).
    assert!(value(&h).0 > start, "the field follows the drag");
    h.drop_at(field.center() + egui::vec2(40.0, 0.0));
    h.run();
    let after = h.state().session.world.agents()[0].spec().body.clone();
    assert_ne!(
        before,
        after,
        "the drag changed the link: {:?}",
        h.state().session.status
    );
}

#[test]
fn the_configuration_space_plot_says_when_it_needs_a_two_link_climber() {
    let h = harness("four-limb.ron");
    let _ = h.get_by_label_contains("shows a climber with 2-link limbs");
}

fn harness_sized(file: &str, size: egui::Vec2) -> Harness<'static, SandboxUi> {
    window(SandboxUi::new(paused(&wall(file))), size, None)
}

#[test]
fn the_panel_holds_still_when_sections_open_or_something_is_selected() {
    let mut h = harness_sized("two-arm-obstacles.ron", egui::vec2(1280.0, 800.0));
    let view = h.state().canvas.view_rect;
    let slider = egui::accesskit::Role::Slider;
    let wind = h.get_by_role_and_label(slider, "wind strength").rect();
    // Opening a section does not widen the panel or move the wall view.
    h.get_by_label("Overlays").click();
    h.run();
    h.run();
    assert_eq!(h.state().canvas.view_rect, view);
    // Selecting a hold, then an obstacle, does not move the controls below.
    h.state_mut().canvas.selection = sandbox::app::ui::Selection::Hold(0);
    h.run();
    h.run();
    assert_eq!(
        h.get_by_role_and_label(slider, "wind strength").rect(),
        wind
    );
    h.state_mut().canvas.selection = sandbox::app::ui::Selection::Obstacle(0);
    h.run();
    h.run();
    assert_eq!(
        h.get_by_role_and_label(slider, "wind strength").rect(),
        wind
    );
    h.state_mut().canvas.selection = sandbox::app::ui::Selection::None;
    h.run();
    h.run();
    assert_eq!(
        h.get_by_role_and_label(slider, "wind strength").rect(),
        wind
    );
}

#[test]
fn the_wheel_over_a_plot_scrolls_the_panel_unless_the_plots_are_unlocked() {
    let mut h = harness_sized("four-limb.ron", egui::vec2(1280.0, 800.0));
    let label = |h: &Harness<'static, SandboxUi>| h.get_by_label("energy over time").rect();
    let wheel = |h: &mut Harness<'static, SandboxUi>, at: egui::Pos2| {
        h.hover_at(at);
        h.run();
        h.event(egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Point,
            delta: egui::vec2(0.0, -120.0),
            phase: egui::TouchPhase::Move,
            source: egui::MouseWheelSource::Wheel,
            modifiers: egui::Modifiers::NONE,
        });
        for _ in 0..4 {
            h.run();
        }
    };
    // Bring the plot into view, wheeling over the top of the panel.
    let top = h.get_by_label("Wall").rect().center();
    while label(&h).bottom() > 600.0 {
        let y = label(&h).top();
        wheel(&mut h, top);
        assert!(label(&h).top() < y, "the panel does not scroll");
    }
    let bounds = |h: &Harness<'static, SandboxUi>| {
        egui_plot::PlotMemory::load(&h.ctx, egui::Id::unique("energy over time"))
            .map(|m| *m.bounds())
    };
    let (before, shown) = (label(&h), bounds(&h));
    wheel(&mut h, before.center_bottom() + egui::vec2(0.0, 40.0));
    let after = label(&h);
    assert!(
        after.top() < before.top() - 20.0,
        "the panel scrolled: {before:?} -> {after:?}"
    );
    assert_eq!(bounds(&h), shown, "the plot did not pan");
    // Unlocked, the plot under the pointer takes the wheel.
    h.state_mut().panels.plots.zoom = true;
    h.run();
    let (before, shown) = (label(&h), bounds(&h));
    wheel(&mut h, before.center_bottom() + egui::vec2(0.0, 40.0));
    assert_ne!(bounds(&h), shown, "the unlocked plot pans");
}

#[test]
fn the_top_bar_stays_one_row_at_1024_by_640() {
    let h = harness_sized("default.ron", egui::vec2(1024.0, 640.0));
    let open = h.get_by_label("Open").rect();
    let help = h.get_by_label("Help").rect();
    assert!(
        (help.top() - open.top()).abs() < 2.0,
        "wrapped: Open {open:?}, Help {help:?}"
    );
    assert!(help.right() <= 1024.0, "Help is cut off: {help:?}");
}

#[test]
fn the_race_opens_its_wall_by_a_plain_path() {
    let mut h = harness("default.ron");
    for open in ["Wall", "Agents", "Environment", "Plots"] {
        h.get_by_label(open).click();
        h.run();
    }
    h.get_by_label("Race").click();
    h.run();
    h.get_by_label("Start race").click();
    h.run();
    let path = h.state().path_text.clone();
    assert!(path.ends_with("race.ron"), "{path}");
    assert!(
        std::path::Path::new(&path)
            .components()
            .all(|c| c != std::path::Component::ParentDir),
        "{path}"
    );
    assert_eq!(h.state().session.world.scenario().name, "race");
}

#[test]
fn two_quick_key_presses_in_one_frame_both_count() {
    let mut h = harness("default.ron");
    let t0 = h.state().session.world.ticks();
    h.key_press(egui::Key::Period);
    h.key_press(egui::Key::Period);
    h.run();
    assert_eq!(h.state().session.world.ticks(), t0 + 2, "two steps");
    let speed = h.state().session.speed;
    h.key_press(egui::Key::Plus);
    h.key_press(egui::Key::Plus);
    h.run();
    assert!((h.state().session.speed - 4.0 * speed).abs() < 1e-6);
}

#[test]
fn the_status_line_shows_the_frame_rate_and_says_when_the_climb_falls_behind() {
    let playing = || Session::open(&wall("default.ron"), 1).unwrap();
    // Two frames a second: a quarter second of climbing each, half real time.
    let size = egui::Vec2::new(1280.0, 800.0);
    let mut h = window(SandboxUi::new(playing()), size, Some(0.5));
    for _ in 0..100 {
        h.step();
    }
    let fps = h.state().fps;
    assert!((fps - 2.0).abs() < 0.1, "{fps} fps");
    let _ = h.get_by_label_contains("2.0 fps");
    let _ = h.get_by_label_contains("behind: 0.50x real time");
    // At 30 frames a second it keeps up and says nothing.
    let mut h = window(SandboxUi::new(playing()), size, Some(1.0 / 30.0));
    for _ in 0..60 {
        h.step();
    }
    assert!(h.query_by_label_contains("behind:").is_none());
}

#[test]
fn adding_a_climber_says_the_climb_restarted() {
    let mut h = harness("default.ron");
    h.get_by_label("Add agent").click();
    h.run();
    let text = h.state().session.status.clone().unwrap().text;
    assert!(
        text.contains("added climber 2") && text.contains("the climb restarted"),
        "{text}"
    );
    assert_eq!(h.state().session.world.agents().len(), 2);
}

#[test]
fn the_colour_sliders_set_a_climbers_colour_and_no_text_lacks_a_glyph() {
    use egui_kittest::kittest::NodeT;
    let mut h = harness("two-arm.ron");
    // The swatch is left of its "colour" label.
    let label = h.get_by_label("colour").rect();
    click_in_view(&mut h, label.left_center() - egui::vec2(20.0, 0.0));
    h.run();
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "red")
        .set_value_accesskit(0.25);
    h.run();
    h.run();
    let c = h.state().session.world.scenario().agents[0].color.unwrap();
    assert!((c[0] - 0.25).abs() < 1e-6, "{c:?}");
    // Every piece of text on screen, in every section, has its glyphs in the fonts.
    for open in ["Overlays", "Race"] {
        h.get_by_label(open).click();
        h.run();
    }
    h.state_mut().help_open = true;
    h.run();
    let mut texts = Vec::new();
    for node in h.root().children_recursive() {
        let n = node.accesskit_node();
        texts.extend(n.label());
        texts.extend(n.value());
    }
    assert!(texts.len() > 50, "{} texts", texts.len());
    let font = egui::FontId::proportional(14.0);
    for t in texts {
        let ok = h.ctx.fonts_mut(|f| f.has_glyphs(&font, &t));
        assert!(ok, "a glyph of {t:?} is missing from the fonts");
    }
}
