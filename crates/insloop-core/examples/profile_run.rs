//! One closed-loop run of a scenario file, for profilers (callgrind, perf):
//! `cargo build --release -p insloop-core --example profile_run` then
//! `valgrind --tool=callgrind target/release/examples/profile_run SCENARIO.toml DURATION_S [RUNS [mc]]`.
//! With `mc` the runs go through the Monte Carlo batch (statistics and
//! percentile histograms, one thread). With `dump PATH` the record of run 0
//! is written to PATH (a line of channel names, then rows of f64 bit
//! patterns in hex): two dumps compare bit for bit with `cmp`, or channel by
//! channel for the largest difference.

use insloop_core::montecarlo::{run_batch, BatchConfig};
use insloop_core::sim::{run, Scenario};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: profile_run SCENARIO.toml DURATION_S [RUNS]");
        std::process::exit(2);
    }
    let text = std::fs::read_to_string(&args[1]).unwrap_or_else(|e| {
        eprintln!("{}: {e}", args[1]);
        std::process::exit(2)
    });
    let mut table: toml::Table = toml::from_str(&text).unwrap_or_else(|e| {
        eprintln!("{}: {e}", args[1]);
        std::process::exit(2)
    });
    let duration: f64 = args[2].parse().unwrap_or_else(|_| {
        eprintln!("DURATION_S: not a number: {}", args[2]);
        std::process::exit(2)
    });
    table.insert("duration_s".into(), toml::Value::Float(duration));
    let runs: u64 = args.get(3).map_or(1, |s| s.parse().unwrap_or(1));
    let sc = Scenario::from_table(table, &args[1]).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    let t0 = std::time::Instant::now();
    if args.get(4).is_some_and(|a| a == "mc") {
        let cfg = BatchConfig {
            seed: sc.seed,
            threads: 1,
            percentile_bins: 256,
            store_runs: false,
        };
        let b = run_batch(|k| run(&sc, k), 0..runs, &cfg).unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(1)
        });
        std::hint::black_box(b);
        let dt = t0.elapsed().as_secs_f64();
        let steps = sc.steps() as f64 * runs as f64;
        println!(
            "mc {runs} runs, {dt:.3} s, {:.3} M steps/s",
            steps / dt / 1e6
        );
        return;
    }
    if args.get(4).is_some_and(|a| a == "dump") {
        let path = args.get(5).unwrap_or_else(|| {
            eprintln!("dump needs a PATH");
            std::process::exit(2)
        });
        let out = run(&sc, 0).unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(1)
        });
        let mut text = String::from("t_s");
        for n in &out.names {
            text.push(' ');
            text.push_str(n);
        }
        text.push('\n');
        for (i, t) in out.t_s.iter().enumerate() {
            text.push_str(&format!("{:016x}", t.to_bits()));
            for c in out.columns() {
                text.push_str(&format!(" {:016x}", c[i].to_bits()));
            }
            text.push('\n');
        }
        // The run's scalars (the stat_… table), one line each.
        for (n, v) in &out.stats {
            text.push_str(&format!("{n} {:016x}\n", v.to_bits()));
        }
        std::fs::write(path, text).unwrap_or_else(|e| {
            eprintln!("{path}: {e}");
            std::process::exit(2)
        });
        println!("{}: {} rows, status {:?}", path, out.t_s.len(), out.status);
        return;
    }
    let mut steps = 0usize;
    for k in 0..runs {
        let out = run(&sc, k).unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(1)
        });
        steps += sc.steps();
        std::hint::black_box(out);
    }
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "{runs} runs, {steps} steps, {dt:.3} s, {:.3} M steps/s",
        steps as f64 / dt / 1e6
    );
}
