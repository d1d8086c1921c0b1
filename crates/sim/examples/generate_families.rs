//! Generates problems of every scene family and prints how many draws each took and how long:
//! `cargo run --release -p m2acd-sim --example generate_families [N]`.

use std::time::Instant;

use m2acd_sim::{Family, ProblemGenerator, TaskConfig};

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(20);
    let gen = ProblemGenerator::new(&TaskConfig::kinematic()).expect("generator");
    println!("| family | problems | failed | straight line free | ms per problem |");
    println!("|---|---|---|---|---|");
    for family in Family::ALL {
        let t = Instant::now();
        let (mut ok, mut failed, mut free) = (0, 0, 0);
        for seed in 0..n {
            match gen.generate(family, seed) {
                Ok(p) => {
                    ok += 1;
                    free += p.straight_line_free as usize;
                }
                Err(e) => {
                    failed += 1;
                    eprintln!("{e}");
                }
            }
        }
        let ms = t.elapsed().as_secs_f64() * 1e3 / n as f64;
        println!("| {} | {ok} | {failed} | {free} | {ms:.1} |", family.name());
    }
}
