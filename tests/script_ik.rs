//! IK, Jacobian, singularity and workspace bindings, through `robosim::script::run_source`:
//! the shapes of the results, the default numeric seed, and errors a script can catch and
//! read.

use robosim::script::{ScriptError, ScriptOptions};
use std::path::Path;

fn opts() -> ScriptOptions {
    ScriptOptions {
        robots_dir: Path::new(env!("CARGO_MANIFEST_DIR")).join("robots"),
        ..ScriptOptions::default()
    }
}

/// Runs `src` with the repository's robots and returns what it printed, or the error.
fn run(src: &str) -> (Vec<String>, Result<(), ScriptError>) {
    let (lines, r) = crate::util::run_script(src, "ik_test.rhai", &opts());
    (lines, r.map(|_| ()))
}

fn printed(src: &str) -> Vec<String> {
    let (out, r) = run(src);
    if let Err(e) = r {
        panic!("script failed: {e}");
    }
    out
}

fn passes(src: &str) {
    printed(src);
}

fn error(src: &str) -> ScriptError {
    run(src).1.expect_err("the script should fail")
}

// ---- ik / ik_all ----------------------------------------------------------------------

#[test]
fn ik_returns_solution_maps_with_every_key() {
    passes(
        r#"
        let r = load_robot("ur5");
        let sols = r.ik(r.fk([0.4, -1.1, 1.3, -0.9, 1.2, 0.5]));
        assert(sols.len() == 8);
        for s in sols {
            for k in ["joints", "config", "within_limits", "kuka_status", "kuka_turn", "turns", "abb_conf"] {
                assert(k in s, `key ${k}`);
            }
            assert(s.joints.len() == 6 && type_of(s.joints[0]) == "f64");
            assert(type_of(s.config) == "string" && s.config.split(" ").len() == 3);
            assert(type_of(s.within_limits) == "bool");
            assert(type_of(s.kuka_status) == "i64" && s.kuka_status >= 0 && s.kuka_status < 8);
            assert(type_of(s.kuka_turn) == "i64" && s.kuka_turn >= 0 && s.kuka_turn < 64);
            assert(s.abb_conf.len() == 4 && type_of(s.abb_conf[0]) == "i64");
        }
        "#,
    );
}

#[test]
fn planar_solutions_are_labelled_up_and_down_without_abb_conf() {
    let out = printed(
        r#"
        let r = load_robot("planar_2r");
        for s in r.ik(pose(1.2, 0.5, 0)) {
            assert(!("abb_conf" in s), "abb_conf only for six joints");
            print(s.config);
        }
        "#,
    );
    assert_eq!(out, ["up", "down"]);
}

#[test]
fn ik_all_lists_every_turn_inside_the_limits() {
    // UR5 joints turn ±360°: each of the 8 branches has 2⁶ equivalents.
    let out = printed(
        r#"
        let r = load_robot("ur5");
        let t = r.fk([0.4, -1.1, 1.3, -0.9, 1.2, 0.5]);
        print(r.ik_all(t).len());
        print(r.ik_all(t).filter(|s| !s.within_limits).len());
        "#,
    );
    assert_eq!(out, ["512", "0"]);
}

#[test]
fn ik_structure_names_the_solver() {
    let out = printed(
        r#"
        for n in ["planar_2r", "planar_3r", "denso_vp6242", "puma560", "ur5", "panda"] {
            print(load_robot(n).ik_structure());
        }
        "#,
    );
    assert_eq!(
        out,
        [
            "planar_2r",
            "planar_3r",
            "spherical_wrist",
            "spherical_wrist",
            "three_parallel",
            "numeric"
        ]
    );
}

// ---- errors ---------------------------------------------------------------------------

#[test]
fn unreachable_target_is_a_readable_error_at_the_call() {
    let e = error("let r = load_robot(\"planar_2r\");\nlet s = r.ik(pose(1.8124, 0, 0));");
    assert_eq!(
        e.message,
        "target is 112.4 mm beyond the reach of planar_2r (max 1700.0 mm)"
    );
    assert_eq!(e.line, Some(2), "{e}");
}

#[test]
fn unreachable_target_can_be_caught_as_the_message_string() {
    let out = printed(
        r#"
        let r = load_robot("planar_2r");
        try {
            r.ik(pose(1.8124, 0, 0));
            print("no error");
        } catch (e) {
            print(type_of(e));
            print(e);
        }
        "#,
    );
    assert_eq!(
        out,
        [
            "string",
            "target is 112.4 mm beyond the reach of planar_2r (max 1700.0 mm)"
        ]
    );
}

#[test]
fn ik_config_with_an_unknown_word_lists_the_labels() {
    let e = error(
        r#"
        let r = load_robot("ur5");
        r.ik_config(r.fk([0.4, -1.1, 1.3, -0.9, 1.2, 0.5]), "sideways");
        "#,
    );
    assert!(e.message.contains("\"sideways\""), "{e}");
    assert!(e.message.contains("front up noflip"), "{e}");
    assert!(e.message.contains("back down flip"), "{e}");
}

#[test]
fn ik_config_without_a_matching_solution_names_label_and_alternatives() {
    // Denso: the back solutions of this target need q1 ≈ −162.8°, outside J1's ±160°.
    let e = error(
        r#"
        let r = load_robot("denso_vp6242");
        r.ik_config(r.fk([0.3, 0.4, 0.5, 0.6, -0.7, 0.8]), "back up");
        "#,
    );
    assert!(e.message.contains("\"back up\""), "{e}");
    assert!(e.message.contains("available: front up flip"), "{e}");
    assert!(
        e.message.contains("outside the limits: back up flip"),
        "{e}"
    );
}

#[test]
fn robot_without_closed_form_says_so() {
    let e = error("load_robot(\"panda\").ik(pose(0.3, 0, 0.5))");
    assert!(e.message.contains("panda has no closed-form IK"), "{e}");
}

#[test]
fn wrong_joint_count_is_an_error_everywhere() {
    for call in [
        "r.jacobian([0, 0, 0])",
        "r.jacobian_tool([0, 0, 0])",
        "r.manipulability([0, 0, 0])",
        "r.condition([0, 0, 0])",
        "r.singularities([0, 0, 0])",
        "r.is_singular([0, 0, 0])",
        "r.ik_closest(r.fk(r.config(\"home\")), [0, 0, 0])",
        "r.ik_numeric(r.fk(r.config(\"home\")), [0, 0, 0])",
    ] {
        let e = error(&format!("let r = load_robot(\"ur5\");\n{call}"));
        assert!(
            e.message.contains("ur5 has 6 joints, got 3 joint values"),
            "{call}: {e}"
        );
        assert_eq!(e.line, Some(2), "{call}: {e}");
    }
    let e = error(
        "let r = load_robot(\"ur5\"); r.ik_closest(r.fk(r.config(\"home\")), r.config(\"home\"), [1, 1])",
    );
    assert!(e.message.contains("got 2 weights"), "{e}");
}

// ---- closest, numeric -----------------------------------------------------------------

#[test]
fn ik_closest_returns_the_nearest_solution() {
    passes(
        r#"
        let r = load_robot("ur5");
        let q = [0.4, -1.1, 1.3, -0.9, 1.2, 0.5];
        assert_near(r.ik_closest(r.fk(q), [0.45, -1.0, 1.2, -0.8, 1.1, 0.6]), q, 1e-9);
        "#,
    );
}

#[test]
fn ik_closest_without_closed_form_runs_the_numeric_solver_from_the_reference() {
    passes(
        r#"
        let r = load_robot("panda");
        let q = r.config("ready");
        let target = r.fk([0.1, -0.2, 0.1, -2.0, 0.1, 2.1, 0.7]);
        let sol = r.ik_closest(target, q);
        assert(sol.len() == 7);
        assert_near(r.fk(sol), target, 1e-8);
        "#,
    );
}

#[test]
fn ik_numeric_returns_a_result_map() {
    passes(
        r#"
        let r = load_robot("ur5");
        let t = r.fk([0.4, -1.1, 1.3, -0.9, 1.2, 0.5]);
        let n = r.ik_numeric(t, [0.3, -1.0, 1.2, -0.8, 1.1, 0.4]);
        for k in ["joints", "converged", "iterations", "attempts", "position_error", "orientation_error", "reason"] {
            assert(k in n, `key ${k}`);
        }
        assert(n.converged && n.reason == () && n.attempts == 1);
        assert_near(r.fk(n.joints), t, 1e-8);
        // Position only: any orientation will do.
        let p = r.ik_numeric(pose(0.3, 0.2, 0.4), [0, -1, 1, 0, 1, 0], #{ mask: [1, 1, 1, 0, 0, 0], restarts: 5 });
        assert(p.converged, `${p}`);
        assert_near(r.fk(p.joints).translation, vec3(0.3, 0.2, 0.4), 1e-8);
        "#,
    );
}

#[test]
fn ik_numeric_default_seed_is_home_or_clamped_zeros() {
    // A target equal to FK of the seed converges before the first step, at the seed itself.
    passes(
        r#"
        let ur5 = load_robot("ur5");
        let n = ur5.ik_numeric(ur5.fk(ur5.config("home")));
        assert(n.converged && n.iterations == 0, `${n}`);
        assert_near(n.joints, ur5.config("home"), 0);

        // The Panda has no `home`: zeros clamped into its limits (joint 4 must stay below 0).
        let panda = load_robot("panda");
        let seed = panda.limits().map(|l| if 0.0 < l[0] { l[0] } else if 0.0 > l[1] { l[1] } else { 0.0 });
        assert(seed[3] < 0.0, "the panda's joint 4 excludes zero");
        let n = panda.ik_numeric(panda.fk(seed));
        assert(n.converged && n.iterations == 0, `${n}`);
        assert_near(n.joints, seed, 0);
        "#,
    );
}

#[test]
fn ik_numeric_options_are_checked() {
    let e = error("let r = load_robot(\"ur5\"); r.ik_numeric(pose(0.3, 0, 0.3), [0, 0, 0, 0, 0, 0], #{ restart: 3 })");
    assert!(e.message.contains("no option \"restart\""), "{e}");
    assert!(e.message.contains("restarts"), "{e}");
    let e = error("let r = load_robot(\"ur5\"); r.ik_numeric(pose(0.3, 0, 0.3), [0, 0, 0, 0, 0, 0], #{ mask: [1, 1, 1] })");
    assert!(e.message.contains("expected 6 weights"), "{e}");
    let e = error("let r = load_robot(\"ur5\"); r.ik_numeric(pose(0.3, 0, 0.3), [0, 0, 0, 0, 0, 0], #{ restarts: 100000, max_iterations: 1000 })");
    assert!(e.message.contains("more than the limit"), "{e}");
}

// ---- Jacobians, singularities, workspace ----------------------------------------------

#[test]
fn jacobian_is_six_rows_of_n_numbers() {
    let out = printed(
        r#"
        for n in ["planar_2r", "ur5", "panda"] {
            let r = load_robot(n);
            let q = [];
            for i in 0..r.dof { q.push(0); }
            let j = r.jacobian(q);
            let jt = r.jacobian_tool(q);
            print(`${j.len()}x${j[0].len()} ${jt.len()}x${jt[5].len()}`);
        }
        "#,
    );
    assert_eq!(out, ["6x2 6x2", "6x6 6x6", "6x7 6x7"]);
}

#[test]
fn singularities_are_maps_with_kind_measure_and_description() {
    let out = printed(
        r#"
        let r = load_robot("ur5");
        for s in r.singularities([0.3, -1.0, 1.2, -0.6, 0, 0.4]) {
            assert(type_of(s.measure) == "f64" && type_of(s.description) == "string");
            print(s.kind);
        }
        print(r.singularities([0.3, -1.0, 1.2, -0.6, 0.9, 0.4]).len());
        print(load_robot("planar_2r").singularities([0.3, 0], 1e-9)[0].kind);
        print(r.manipulability([0.3, -1.0, 1.2, -0.6, 0, 0.4]) < 1e-12);
        "#,
    );
    assert_eq!(out, ["wrist", "0", "workspace boundary", "true"]);
}

#[test]
fn workspace_of_planar_arms_and_estimates_of_others() {
    passes(
        r#"
        let w = load_robot("planar_2r").workspace();
        assert_near(w.reachable, [0.3, 1.7], 1e-12);
        assert(w.dexterous == ());
        let e = load_robot("ur5").reach_estimate(500);
        // No farther than all link lengths together: d1 + a2 + a3 + d4 + d5 + d6.
        let bound = 0.089159 + 0.425 + 0.39225 + 0.10915 + 0.09465 + 0.0823;
        assert(e.reach > 0.5 && e.reach <= bound && e.min_reach <= e.reach, `${e}`);
        assert(e.samples == 500);
        assert(type_of(e.bbox_min) == "Vec3" && e.bbox_min.x <= e.bbox_max.x);
        "#,
    );
    let e = error("load_robot(\"ur5\").workspace()");
    assert!(e.message.contains("not a planar arm"), "{e}");
    assert!(e.message.contains("reach_estimate"), "{e}");
    let e = error("load_robot(\"ur5\").reach_estimate(0)");
    assert!(e.message.contains("samples must be between 1 and"), "{e}");
}
