//! Unit tests of the step API and the vector env: equality with single envs, independence
//! of `num_envs` and threads, the autoreset rules, seeding, action checks, observations.

use super::*;
use crate::sim::recorded_commands;

/// The arena with `robots` robots.
fn arena(robots: u32) -> Arc<World> {
    Arc::new(
        World::bundled("arena-2x2.5")
            .unwrap()
            .with_robot_count(robots)
            .unwrap(),
    )
}

/// Episodes of `duration` seconds.
fn spec(world: &World, duration: f64) -> EpisodeSpec {
    EpisodeSpec {
        duration,
        ..EpisodeSpec::of(world)
    }
}

/// A deterministic action for env `env`, robot `robot` at step `k`, sometimes out of
/// range (clipped by default).
fn action(env: usize, robot: usize, k: usize) -> [f64; 3] {
    let x = (k * 7 + env * 13 + robot * 29) as f64;
    [
        2.0 * x.sin() * std::f64::consts::PI,
        0.3 * (0.5 + 0.5 * (1.3 * x).cos()),
        if (k + env).is_multiple_of(11) {
            1.0
        } else {
            0.0
        },
    ]
}

/// The actions of every env at step `k`, `(num_envs, robots, 3)` flat.
fn actions(num_envs: usize, robots: usize, k: usize) -> Vec<f64> {
    (0..num_envs)
        .flat_map(|e| (0..robots).flat_map(move |r| action(e, r, k)))
        .collect()
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn env_i_of_a_vector_env_is_the_env_of_its_seed_step_for_step() {
    let (n, robots, master) = (3, 2, 5);
    let world = arena(robots as u32);
    let sp = spec(&world, 3.0);
    let mut v = VectorEnv::new(
        Arc::clone(&world),
        n,
        master,
        sp.clone(),
        Autoreset::NextStep,
        Some(2),
    )
    .unwrap();
    v.reset(&Seeds::Next, None).unwrap();
    let mut singles: Vec<Env> = (0..n)
        .map(|i| {
            let mut e = Env::new(
                Arc::clone(&world),
                env_seed(master, i as u64),
                0,
                sp.clone(),
            )
            .unwrap();
            e.reset(None).unwrap();
            e
        })
        .collect();
    let per = robots * OBS_DIM;
    let mut o = vec![0f32; per];
    let mut ended = vec![false; n];
    let mut resets = 0;
    for k in 0..40 {
        let a = actions(n, robots, k);
        v.step(&a).unwrap();
        for (i, e) in singles.iter_mut().enumerate() {
            if ended[i] {
                e.reset(None).unwrap();
                ended[i] = false;
                resets += 1;
                assert!(v.reset_now().nth(i).unwrap());
                assert_eq!(v.rewards()[i * robots], 0.0);
            } else {
                let out = e.step(&a[i * robots * 3..(i + 1) * robots * 3]).unwrap();
                assert_eq!(v.rewards()[i * robots].to_bits(), out.reward.to_bits());
                assert_eq!(v.rewards()[i * robots + 1].to_bits(), out.reward.to_bits());
                assert_eq!(v.terminated()[i * robots], out.terminated);
                assert_eq!(v.truncated()[i * robots], out.truncated);
                ended[i] = out.ended();
            }
            e.observe(&mut o);
            assert_eq!(
                bits(&o),
                bits(&v.obs()[i * per..(i + 1) * per]),
                "step {k}, env {i}"
            );
            let (a, b) = (e.sim().unwrap(), v.env(i).unwrap().sim().unwrap());
            assert_eq!(a.steps(), b.steps());
            assert!(a.poses().eq(b.poses()), "step {k}, env {i}");
        }
    }
    // 3 s episodes: the reset takes the first of 15 control periods, 14 steps follow.
    assert_eq!(resets, 2 * n);
    assert_eq!(v.env(0).unwrap().episodes(), 3);
}

#[test]
fn results_do_not_depend_on_num_envs_or_threads() {
    let world = arena(1);
    let sp = spec(&world, 2.0);
    let run = |n: usize, threads: usize| {
        let mut v = VectorEnv::new(
            Arc::clone(&world),
            n,
            9,
            sp.clone(),
            Autoreset::SameStep,
            Some(threads),
        )
        .unwrap();
        v.reset(&Seeds::Next, None).unwrap();
        let mut trace = Vec::new();
        for k in 0..25 {
            // The first two envs get the same actions whatever n.
            let a: Vec<f64> = (0..n).flat_map(|e| action(e, 0, k)).collect();
            v.step(&a).unwrap();
            trace.push((
                bits(&v.obs()[..2 * OBS_DIM]),
                bits(&v.final_obs()[..2 * OBS_DIM]),
                v.rewards()[..2]
                    .iter()
                    .map(|r| r.to_bits())
                    .collect::<Vec<_>>(),
            ));
        }
        trace
    };
    let one = run(2, 1);
    assert_eq!(one, run(2, 2));
    assert_eq!(one, run(5, 2));
    assert_eq!(one, run(7, 1));
}

#[test]
fn next_step_autoreset_resets_at_the_step_after_the_end() {
    let world = arena(1);
    // 1 s: the reset takes one control period, 4 steps end it.
    let mut v = VectorEnv::new(
        Arc::clone(&world),
        2,
        3,
        spec(&world, 1.0),
        Autoreset::NextStep,
        Some(1),
    )
    .unwrap();
    v.reset(&Seeds::Next, None).unwrap();
    let go = vec![0.0, 0.2, 0.0, 0.0, 0.2, 0.0];
    for _ in 0..3 {
        v.step(&go).unwrap();
        assert!(!v.truncated()[0]);
    }
    v.step(&go).unwrap();
    assert!(v.truncated()[0] && v.truncated()[1] && !v.terminated()[0]);
    assert!(v.ended().all(|e| e));
    // The next step's actions are ignored (not even checked): it is the new episode's
    // first observation.
    v.step(&[f64::NAN; 6]).unwrap();
    assert!(v.reset_now().all(|r| r));
    assert!(!v.truncated()[0] && v.rewards()[0] == 0.0);
    let mut fresh = Env::new(Arc::clone(&world), env_seed(3, 0), 0, spec(&world, 1.0)).unwrap();
    fresh.reset(None).unwrap();
    fresh.reset(None).unwrap();
    let mut o = vec![0f32; OBS_DIM];
    fresh.observe(&mut o);
    assert_eq!(bits(&o), bits(&v.obs()[..OBS_DIM]));
    let env = v.env(0).unwrap();
    assert_eq!((env.episodes(), env.episode().unwrap().cycles()), (2, 0));
    assert_eq!(env.sim().unwrap().steps(), fresh.sim().unwrap().steps());
    v.step(&go).unwrap();
    assert!(!v.reset_now().any(|r| r));
}

#[test]
fn same_step_autoreset_gives_the_final_observation_and_the_new_first_one() {
    let world = arena(1);
    let sp = spec(&world, 1.0);
    let mut same = VectorEnv::new(
        Arc::clone(&world),
        1,
        4,
        sp.clone(),
        Autoreset::SameStep,
        Some(1),
    )
    .unwrap();
    let mut next = VectorEnv::new(
        Arc::clone(&world),
        1,
        4,
        sp.clone(),
        Autoreset::NextStep,
        Some(1),
    )
    .unwrap();
    same.reset(&Seeds::Next, None).unwrap();
    next.reset(&Seeds::Next, None).unwrap();
    for k in 0..4 {
        let a = actions(1, 1, k);
        same.step(&a).unwrap();
        next.step(&a).unwrap();
        assert_eq!(same.rewards(), next.rewards());
        assert_eq!(same.truncated(), next.truncated());
    }
    assert!(same.truncated()[0] && same.reset_now().all(|r| r));
    assert!(!same.ended().any(|e| e));
    // The final observation is the ended episode's last one; the observation is the new
    // episode's first, which next-step autoreset gives one step later.
    assert_eq!(bits(same.final_obs()), bits(next.obs()));
    next.step(&actions(1, 1, 4)).unwrap();
    assert_eq!(bits(same.obs()), bits(next.obs()));
    assert_eq!(same.env(0).unwrap().episodes(), 2);
}

#[test]
fn disabled_autoreset_refuses_an_ended_env_until_reset_by_mask() {
    let world = arena(1);
    let mut v = VectorEnv::new(
        Arc::clone(&world),
        2,
        1,
        spec(&world, 1.0),
        Autoreset::Disabled,
        Some(1),
    )
    .unwrap();
    v.reset(&Seeds::Next, None).unwrap();
    for k in 0..4 {
        v.step(&actions(2, 1, k)).unwrap();
    }
    assert!(v.truncated()[0]);
    let e = v.step(&actions(2, 1, 4)).unwrap_err();
    assert!(
        e.to_string().contains("env 0") && e.to_string().contains("reset"),
        "{e}"
    );
    let before = v.obs()[OBS_DIM..].to_vec();
    v.reset(&Seeds::Next, Some(&[true, false])).unwrap();
    assert_eq!(v.env(0).unwrap().episodes(), 2);
    assert_eq!(v.env(1).unwrap().episodes(), 1);
    assert_eq!(bits(&v.obs()[OBS_DIM..]), bits(&before));
    // Env 1 has ended too.
    assert!(
        v.step(&actions(2, 1, 5))
            .unwrap_err()
            .to_string()
            .contains("env 1")
    );
    v.reset(&Seeds::Next, Some(&[false, true])).unwrap();
    v.step(&actions(2, 1, 5)).unwrap();
    assert!(v.reset(&Seeds::Next, Some(&[true])).is_err());
}

#[test]
fn unseeded_resets_draw_new_episodes_and_the_stream_repeats_from_its_seed() {
    let world = arena(1);
    let mut e = Env::new(Arc::clone(&world), 0, 0, spec(&world, 5.0)).unwrap();
    // The arena's start pose is fixed: episodes differ in their noise and track slip.
    let start = |e: &mut Env| {
        for _ in 0..10 {
            e.step(&[0.3, 0.2, 0.0]).unwrap();
        }
        e.sim().unwrap().poses().next().unwrap().1
    };
    e.reset(Some(17)).unwrap();
    let a = start(&mut e);
    e.reset(None).unwrap();
    let b = start(&mut e);
    e.reset(None).unwrap();
    let c = start(&mut e);
    assert!(a != b && b != c && a != c);
    e.reset(Some(17)).unwrap();
    assert_eq!(start(&mut e), a);
    e.reset(None).unwrap();
    assert_eq!(start(&mut e), b);
    // Episode k of seed s is trial k of master seed s.
    assert_eq!(e.sim().unwrap().scenario().trial(), 1);
    assert_eq!(e.sim().unwrap().scenario().seed(), 17);
    // A vector env's master seed seeds env i with env_seed(master, i).
    let mut v = VectorEnv::new(
        Arc::clone(&world),
        2,
        0,
        spec(&world, 5.0),
        Autoreset::NextStep,
        None,
    )
    .unwrap();
    v.reset(&Seeds::Master(17), None).unwrap();
    assert_eq!(v.env(1).unwrap().seed(), env_seed(17, 1));
    v.reset(&Seeds::PerEnv(vec![17, 4]), None).unwrap();
    let mut o = vec![0f32; OBS_DIM];
    let mut first = Env::new(Arc::clone(&world), 17, 0, spec(&world, 5.0)).unwrap();
    first.reset(None).unwrap();
    first.observe(&mut o);
    assert_eq!(bits(&o), bits(&v.obs()[..OBS_DIM]));
    assert!(
        v.env(0)
            .unwrap()
            .sim()
            .unwrap()
            .poses()
            .eq(first.sim().unwrap().poses())
    );
    assert_eq!(v.env(1).unwrap().seed(), 4);
    assert!(v.reset(&Seeds::PerEnv(vec![1]), None).is_err());
    assert_ne!(env_seed(17, 0), env_seed(17, 1));
    assert_ne!(env_seed(17, 0), env_seed(18, 0));
}

#[test]
fn actions_are_checked_before_anything_moves() {
    let world = arena(2);
    let mut e = Env::new(Arc::clone(&world), 2, 0, spec(&world, 60.0)).unwrap();
    e.reset(None).unwrap();
    let steps = e.sim().unwrap().steps();
    let events = e.sim().unwrap().events().len();
    for (k, field) in ACTION_FIELDS.iter().enumerate() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut a = vec![0.0, 0.1, 0.0, 0.0, 0.1, 0.0];
            a[3 + k] = bad;
            let err = e.step(&a).unwrap_err().to_string();
            assert!(err.contains("robot_1") && err.contains(field), "{err}");
        }
    }
    assert!(
        e.step(&[0.0; 5])
            .unwrap_err()
            .to_string()
            .contains("expected 2 robots")
    );
    assert_eq!(e.sim().unwrap().steps(), steps);
    assert_eq!(e.sim().unwrap().events().len(), events);
    let max = world.spec().controller.max_speed;
    assert_eq!(
        check_action(0, [100.0, 5.0, -1.0], max, OutOfRange::Clip).unwrap(),
        [std::f64::consts::PI, max, 0.0]
    );
    assert_eq!(
        check_action(0, [-100.0, -1.0, 0.7], max, OutOfRange::Clip).unwrap(),
        [-std::f64::consts::PI, 0.0, 1.0]
    );
    let err = check_action(3, [0.0, 5.0, 0.0], max, OutOfRange::Refuse).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!("robot_3: speed = 5 is out of range: expected 0..={max}")
    );
    // A clipped action drives the robots as the in-range one does.
    let mut clipped = Env::new(Arc::clone(&world), 2, 0, spec(&world, 60.0)).unwrap();
    let mut inside = Env::new(Arc::clone(&world), 2, 0, spec(&world, 60.0)).unwrap();
    clipped.reset(None).unwrap();
    inside.reset(None).unwrap();
    let pi = std::f64::consts::PI;
    for _ in 0..10 {
        clipped.step(&[9.0, 7.0, 0.2, -9.0, -3.0, 3.0]).unwrap();
        inside.step(&[pi, max, 0.0, -pi, 0.0, 1.0]).unwrap();
    }
    assert!(
        clipped
            .sim()
            .unwrap()
            .poses()
            .eq(inside.sim().unwrap().poses())
    );
    // Refused out of range with the option, naming the env in a vector env.
    let refuse = EpisodeSpec {
        out_of_range: OutOfRange::Refuse,
        ..spec(&world, 60.0)
    };
    let mut v = VectorEnv::new(
        Arc::clone(&world),
        2,
        0,
        refuse,
        Autoreset::NextStep,
        Some(1),
    )
    .unwrap();
    v.reset(&Seeds::Next, None).unwrap();
    let mut a = vec![0.0; 12];
    a[9] = 100.0;
    let err = v.step(&a).unwrap_err().to_string();
    assert!(err.contains("env 1, robot_1: heading = 100"), "{err}");
    assert_eq!(v.env(0).unwrap().sim().unwrap().steps(), steps);
}

#[test]
fn actions_are_recorded_commands_that_replay_the_episode() {
    let world = arena(2);
    let mut e = Env::new(Arc::clone(&world), 6, 0, spec(&world, 60.0)).unwrap();
    e.reset(None).unwrap();
    for k in 0..30 {
        e.step(&actions(1, 2, k)).unwrap();
    }
    let sim = e.sim().unwrap();
    let commands = recorded_commands(sim.events());
    assert!(
        commands
            .iter()
            .filter(|(_, c)| matches!(c, Command::Drive { .. }))
            .count()
            > 30
    );
    let again = Simulation::replay(sim.scenario(), &commands, sim.steps(), &mut ()).unwrap();
    assert!(again.poses().eq(sim.poses()));
    assert_eq!(again.coverage().visits(), sim.coverage().visits());
}

#[test]
fn observations_are_finite_and_in_their_ranges() {
    let world = arena(3);
    let mut v = VectorEnv::new(
        Arc::clone(&world),
        4,
        2,
        spec(&world, 20.0),
        Autoreset::NextStep,
        None,
    )
    .unwrap();
    v.reset(&Seeds::Next, None).unwrap();
    let max_range = world.spec().robot.ir.max_range as f32;
    let (mut hits, mut misses, mut bumps) = (0, 0, 0);
    for k in 0..300 {
        v.step(&actions(4, 3, k)).unwrap();
        for o in v.obs().chunks_exact(OBS_DIM) {
            assert!(o.iter().all(|x| x.is_finite()), "{o:?}");
            for j in 0..6 {
                assert!((0.0..=max_range).contains(&o[j]));
                assert!(o[6 + j] == 0.0 || o[6 + j] == 1.0);
                if o[6 + j] == 1.0 {
                    hits += 1;
                } else {
                    misses += 1;
                    assert_eq!(o[j], max_range);
                }
            }
            assert!((0.0..=4.0).contains(&o[12]) && (0.0..=4.0).contains(&o[13]));
            bumps += o[14] as usize;
        }
    }
    assert!(
        hits > 0 && misses > 0 && bumps > 0,
        "{hits} {misses} {bumps}"
    );
}

#[test]
fn the_idleness_reward_is_minus_the_mean_idleness_over_the_step() {
    let world = arena(1);
    let sp = EpisodeSpec {
        reward: Reward::Idleness,
        ..spec(&world, 60.0)
    };
    let mut e = Env::new(Arc::clone(&world), 1, 0, sp).unwrap();
    e.reset(None).unwrap();
    let mut last = f64::INFINITY;
    for k in 0..5 {
        let r = e.step(&[0.0, 0.0, 0.0]).unwrap().reward;
        // Standing still, the patches not under the robot only grow idle.
        let t = e.sim().unwrap().time();
        assert!(r < 0.0 && r > -t && r < last, "step {k}: {r}");
        last = r;
    }
}

#[test]
fn bad_settings_are_refused_with_the_field_named() {
    let world = arena(1);
    let e = |sp: EpisodeSpec| sp.check().unwrap_err().to_string();
    assert!(
        e(EpisodeSpec {
            coverages: 0,
            ..spec(&world, 1.0)
        })
        .starts_with("coverages")
    );
    assert!(e(spec(&world, f64::NAN)).starts_with("duration"));
    assert!(
        e(EpisodeSpec {
            max_cycles: Some(0),
            ..spec(&world, 1.0)
        })
        .starts_with("max_cycles")
    );
    let v = |n, t| {
        VectorEnv::new(
            Arc::clone(&world),
            n,
            0,
            spec(&world, 1.0),
            Autoreset::NextStep,
            t,
        )
        .unwrap_err()
        .to_string()
    };
    assert!(v(0, None).starts_with("num_envs"));
    assert!(v(1, Some(0)).starts_with("threads"));
    let mut x = VectorEnv::new(
        Arc::clone(&world),
        1,
        0,
        spec(&world, 1.0),
        Autoreset::NextStep,
        None,
    )
    .unwrap();
    assert!(x.step(&[0.0; 3]).unwrap_err().to_string().contains("reset"));
    x.reset(&Seeds::Next, None).unwrap();
    assert!(
        x.step(&[0.0; 4])
            .unwrap_err()
            .to_string()
            .starts_with("actions")
    );
}

#[test]
fn max_cycles_truncates() {
    let world = arena(1);
    let sp = EpisodeSpec {
        max_cycles: Some(3),
        ..spec(&world, 60.0)
    };
    let mut e = Env::new(Arc::clone(&world), 1, 0, sp).unwrap();
    e.reset(None).unwrap();
    assert!(!e.step(&[0.0; 3]).unwrap().truncated);
    assert!(!e.step(&[0.0; 3]).unwrap().truncated);
    assert!(e.step(&[0.0; 3]).unwrap().truncated);
    assert!(e.step(&[0.0; 3]).is_err());
}

#[test]
fn an_episode_follows_robots_added_and_removed() {
    let world = arena(2);
    let scenario = Scenario::new(Arc::clone(&world), 3, 0);
    let mut sim = Simulation::new(&scenario).unwrap();
    let mut e = Episode::begin(&mut sim, spec(&world, 60.0), &mut ()).unwrap();
    e.step(&mut sim, &[0.0, 0.2, 0.0, 0.5, 0.2, 0.0], &mut ())
        .unwrap();
    assert!(!e.follow(&mut sim).unwrap());
    sim.apply(Command::AddRobot { at: None }).unwrap();
    assert!(e.follow(&mut sim).unwrap());
    assert_eq!(e.robots(), &[RobotId(0), RobotId(1), RobotId(2)]);
    // The new robot stands still under external control; the others keep their actions.
    let start = sim.pose(RobotId(2)).unwrap();
    let before = sim.pose(RobotId(0)).unwrap();
    e.step(
        &mut sim,
        &[0.0, 0.2, 0.0, 0.5, 0.2, 0.0, 0.0, 0.0, 0.0],
        &mut (),
    )
    .unwrap();
    let now = sim.pose(RobotId(2)).unwrap();
    assert!(
        (now.x - start.x).hypot(now.y - start.y) < 1e-3,
        "{start:?} -> {now:?}"
    );
    let moved = sim.pose(RobotId(0)).unwrap();
    assert!((moved.x - before.x).hypot(moved.y - before.y) > 0.01);
    assert!(e.step(&mut sim, &[0.0; 6], &mut ()).is_err());
    sim.apply(Command::RemoveRobot { robot: 0 }).unwrap();
    assert!(e.follow(&mut sim).unwrap());
    assert_eq!(e.robots(), &[RobotId(1), RobotId(2)]);
    e.step(&mut sim, &[0.0, 0.2, 0.0, 0.0, 0.2, 0.0], &mut ())
        .unwrap();
    let mut o = vec![0f64; 2 * OBS_DIM];
    e.observe(&sim, &mut o);
    assert!(o.iter().all(|x| x.is_finite()));
}

#[test]
fn own_area_rewards_credit_the_robot_that_covered_and_add_up_to_the_team_area() {
    let world = arena(2);
    let run = |reward: Reward| {
        let sp = EpisodeSpec {
            reward,
            ..spec(&world, 600.0)
        };
        let mut v =
            VectorEnv::new(Arc::clone(&world), 1, 8, sp, Autoreset::SameStep, Some(1)).unwrap();
        v.reset(&Seeds::Next, None).unwrap();
        let mut out = Vec::new();
        for k in 0..400 {
            // Robot 0 goes round; robot 1 stands still for the first 50 steps.
            let a = if k < 50 {
                [0.3, 0.2, 0.0, 0.0, 0.0, 0.0]
            } else {
                [0.3, 0.2, 0.0, -0.3, 0.2, 0.0]
            };
            v.step(&a).unwrap();
            out.push((
                v.rewards().to_vec(),
                v.env(0).unwrap().sim().unwrap().coverage().completed(),
            ));
        }
        out
    };
    let (own, team) = (run(Reward::OwnArea), run(Reward::TeamArea));
    let mut firsts = [0.0; 2];
    for (k, ((o, _), (t, _))) in own.iter().zip(&team).enumerate() {
        assert!(o[0] >= 0.0 && o[1] >= 0.0);
        assert!(
            (o[0] + o[1] - t[0]).abs() < 1e-9,
            "step {k}: {o:?} vs {t:?}"
        );
        if k < 50 {
            firsts[0] += o[0];
            firsts[1] += o[1];
        }
    }
    assert!(firsts[0] > 0.0 && firsts[1] == 0.0, "{firsts:?}");
    assert!(own.iter().any(|(o, _)| o[1] > 0.0));
}

#[test]
fn own_area_rewards_count_a_completed_coverage_like_the_team_reward() {
    // A small coverable region (a wide wall margin): coverages complete within the run.
    let setting: crate::world::Setting = "coverage.wall_margin=0.7".parse().unwrap();
    let world = Arc::new(
        World::bundled_with("arena-2x2.5", &[setting])
            .unwrap()
            .with_robot_count(2)
            .unwrap(),
    );
    let run = |reward: Reward| {
        let sp = EpisodeSpec {
            reward,
            coverages: 1000,
            ..spec(&world, 600.0)
        };
        let mut e = Env::new(Arc::clone(&world), 2, 0, sp).unwrap();
        e.reset(None).unwrap();
        // Driven by the Pebbles controller, fed the readings of each tick.
        let params = world.spec().controller.clone();
        let mut pebbles: Vec<_> = (0..2)
            .map(|_| ant_core::controller::Pebbles::new(params.clone()).unwrap())
            .collect();
        let mut out = Vec::new();
        for _ in 0..1500 {
            let mut a = [0.0; 6];
            for (r, p) in pebbles.iter_mut().enumerate() {
                let (readings, _) = e.sim().unwrap().last_tick(RobotId(r as u32)).unwrap();
                let c = p.tick(&readings);
                a[3 * r..3 * r + 3].copy_from_slice(&[
                    c.heading,
                    c.speed,
                    f64::from(u8::from(c.reverse)),
                ]);
            }
            e.step(&a).unwrap();
            out.push(e.episode().unwrap().rewards().to_vec());
        }
        (out, e.sim().unwrap().coverage().completed())
    };
    let ((own, completed), (team, _)) = (run(Reward::OwnArea), run(Reward::TeamArea));
    assert!(completed >= 1, "{completed}");
    for (k, (o, t)) in own.iter().zip(&team).enumerate() {
        assert!(
            (o[0] + o[1] - t[0]).abs() < 1e-9,
            "step {k}: {o:?} vs {t:?}"
        );
    }
}
