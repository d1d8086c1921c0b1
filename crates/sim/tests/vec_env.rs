//! `VecEnv`: NEXT_STEP autoreset semantics, determinism across thread counts, bad input.

use m2acd_sim::{ReachTask, SimError, TaskConfig, VecEnv, OBS_DIM};

struct Buffers {
    obs: Vec<f32>,
    rew: Vec<f32>,
    term: Vec<bool>,
    trunc: Vec<bool>,
}

impl Buffers {
    fn new(n: usize) -> Self {
        Self {
            obs: vec![0.0; n * OBS_DIM],
            rew: vec![0.0; n],
            term: vec![false; n],
            trunc: vec![false; n],
        }
    }
}

fn run(n: usize, threads: usize, steps: usize) -> Vec<u32> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut cfg = TaskConfig::kinematic();
        cfg.max_steps = 20;
        let mut v = VecEnv::new(cfg, n).unwrap();
        let mut b = Buffers::new(n);
        let seeds: Vec<u64> = (0..n as u64).map(|i| 1000 + i).collect();
        v.reset(&seeds, &mut b.obs).unwrap();
        let mut trace: Vec<u32> = b.obs.iter().map(|x| x.to_bits()).collect();
        for t in 0..steps {
            let actions: Vec<f32> = (0..n * 3)
                .map(|k| (((k * 7 + t * 13) % 21) as f32 - 10.0) / 10.0)
                .collect();
            v.step(&actions, &mut b.obs, &mut b.rew, &mut b.term, &mut b.trunc)
                .unwrap();
            trace.extend(b.obs.iter().map(|x| x.to_bits()));
            trace.extend(b.rew.iter().map(|x| x.to_bits()));
            trace.extend(b.term.iter().chain(&b.trunc).map(|&x| x as u32));
        }
        trace
    })
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let one = run(6, 1, 50);
    assert_eq!(one, run(6, 2, 50));
    assert_eq!(one, run(6, 1, 50));
}

#[test]
fn next_step_autoreset_matches_a_single_task() {
    let mut cfg = TaskConfig::kinematic();
    cfg.max_steps = 5;
    let mut v = VecEnv::new(cfg.clone(), 2).unwrap();
    let mut b = Buffers::new(2);
    v.reset(&[11, 12], &mut b.obs).unwrap();
    let mut single = ReachTask::new(cfg).unwrap();
    single.reset(11).unwrap();
    assert_eq!(&b.obs[..OBS_DIM], single.observation());
    let a = [0.3f32, -0.2, 0.1, 0.0, 0.0, 0.0];
    for k in 1..=5 {
        v.step(&a, &mut b.obs, &mut b.rew, &mut b.term, &mut b.trunc)
            .unwrap();
        let s = single.step([0.3, -0.2, 0.1]).unwrap();
        assert_eq!(&b.obs[..OBS_DIM], single.observation());
        assert_eq!(b.rew[0], s.reward);
        assert_eq!(b.trunc[0], k == 5);
        assert_eq!(b.trunc[1], k == 5);
    }
    // The step after the truncation resets: action ignored, reward 0, no flags.
    v.step(&[1.0; 6], &mut b.obs, &mut b.rew, &mut b.term, &mut b.trunc)
        .unwrap();
    let reset_obs = single.reset_next().unwrap().to_vec();
    assert_eq!(&b.obs[..OBS_DIM], &reset_obs[..]);
    assert_eq!(b.rew, vec![0.0, 0.0]);
    assert_eq!(b.term, vec![false, false]);
    assert_eq!(b.trunc, vec![false, false]);
    assert_eq!(v.autoreset_mask(), &[true, true]);
    // … and the new episode continues from the env's own RNG stream.
    v.step(&a, &mut b.obs, &mut b.rew, &mut b.term, &mut b.trunc)
        .unwrap();
    single.step([0.3, -0.2, 0.1]).unwrap();
    assert_eq!(&b.obs[..OBS_DIM], single.observation());
    assert_eq!(v.autoreset_mask(), &[false, false]);
}

#[test]
fn bad_buffers_and_actions_are_errors() {
    let mut v = VecEnv::new(TaskConfig::kinematic(), 2).unwrap();
    let mut b = Buffers::new(2);
    assert!(matches!(
        v.reset(&[1], &mut b.obs),
        Err(SimError::BufferLength { name: "seeds", .. })
    ));
    v.reset(&[1, 2], &mut b.obs).unwrap();
    let before = b.obs.clone();
    let mut a = [0.0f32; 6];
    a[4] = f32::NAN;
    let e = v
        .step(&a, &mut b.obs, &mut b.rew, &mut b.term, &mut b.trunc)
        .unwrap_err();
    assert!(matches!(e, SimError::NonFiniteAction { index: 4, .. }));
    assert_eq!(b.obs, before);
    assert!(v
        .step(&[0.0; 5], &mut b.obs, &mut b.rew, &mut b.term, &mut b.trunc)
        .is_err());
    assert!(VecEnv::new(TaskConfig::kinematic(), 0).is_err());
}
