//! Env steps per second of the reach task: single env in both control modes, and `VecEnv`
//! with N = 1, 16, 64 on 1 and 2 rayon threads. Actions are a fixed pseudo-random sequence;
//! finished episodes are reset from the env's own RNG (counted in the step time, as in
//! training).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use m2acd_sim::{ControlMode, ReachTask, TaskConfig, VecEnv, OBS_DIM};

fn actions(n: usize) -> Vec<[f32; 3]> {
    let mut s = 0x2545f4914f6cdd1du64;
    (0..n)
        .map(|_| {
            let mut a = [0f32; 3];
            for v in &mut a {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                *v = (s >> 40) as f32 / (1u64 << 23) as f32 - 1.0;
            }
            a
        })
        .collect()
}

fn single(c: &mut Criterion) {
    let acts = actions(4096);
    let mut g = c.benchmark_group("sim_single_env");
    g.throughput(Throughput::Elements(1));
    for mode in [ControlMode::Kinematic, ControlMode::Dynamic] {
        let mut task = ReachTask::new(TaskConfig {
            mode,
            ..TaskConfig::default()
        })
        .unwrap();
        task.reset(1).unwrap();
        let mut k = 0usize;
        g.bench_function(format!("{mode:?}"), |b| {
            b.iter(|| {
                let out = task.step(acts[k % acts.len()]).unwrap();
                k += 1;
                if out.terminated || out.truncated {
                    task.reset_next().unwrap();
                }
                out.reward
            })
        });
    }
    g.finish();
}

fn vec_env(c: &mut Criterion) {
    let mut g = c.benchmark_group("sim_vec_env_kinematic");
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        for n in [1usize, 16, 64] {
            g.throughput(Throughput::Elements(n as u64));
            let mut v = VecEnv::new(TaskConfig::kinematic(), n).unwrap();
            let mut obs = vec![0f32; n * OBS_DIM];
            let seeds: Vec<u64> = (0..n as u64).collect();
            pool.install(|| v.reset(&seeds, &mut obs)).unwrap();
            let acts: Vec<f32> = actions(n * 64).into_iter().flatten().collect();
            let (mut rew, mut term, mut trunc) = (vec![0f32; n], vec![false; n], vec![false; n]);
            let mut k = 0usize;
            g.bench_function(format!("n{n}_threads{threads}"), |b| {
                b.iter(|| {
                    let off = (k % 64) * n * 3;
                    k += 1;
                    pool.install(|| {
                        v.step(
                            &acts[off..off + n * 3],
                            &mut obs,
                            &mut rew,
                            &mut term,
                            &mut trunc,
                        )
                    })
                    .unwrap();
                    rew[0]
                })
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_secs(1));
    targets = single, vec_env
}
criterion_main!(benches);
