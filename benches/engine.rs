//! Criterion benchmarks of the paper's workload: loading and statistics of a 1280 x 1024 map, the
//! heightfield build and the 50 000-ray trace at 75 deg, and the tracer's throughput.
//!
//! Run with `cargo bench --bench engine`; `gonio bench` prints the same steps as one table.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gonio::formats::{load, write_x3p, ReadOptions};
use gonio::roughness::roughness;
use gonio::trace::{trace, EdgeMode, Heightfield, TraceConfig};
use std::hint::black_box;

fn paper_map() -> gonio::surface::HeightMap {
    gonio::study::benchmark::paper_sized_gaussian().expect("a valid Gaussian spec")
}

fn surface_benches(c: &mut Criterion) {
    let map = paper_map();
    let dir = std::env::temp_dir().join(format!("gonio-criterion-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("paper.x3p");
    write_x3p(&map, &path).expect("write the X3P");
    let options = ReadOptions::default();
    let mut group = c.benchmark_group("surface_1280x1024");
    group.sample_size(20);
    group.bench_function("read_file_bytes", |b| {
        b.iter(|| black_box(std::fs::read(&path).expect("read")))
    });
    group.bench_function("load_x3p", |b| {
        b.iter(|| black_box(load(&path, &options).expect("load")))
    });
    group.bench_function("level_and_all_parameters", |b| {
        b.iter(|| black_box(roughness(&map.levelled().expect("level")).expect("roughness")))
    });
    group.bench_function("load_level_all_parameters", |b| {
        b.iter(|| {
            let m = load(&path, &options).expect("load");
            black_box(roughness(&m.levelled().expect("level")).expect("roughness"))
        })
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

fn trace_benches(c: &mut Criterion) {
    let map = paper_map();
    let mut group = c.benchmark_group("trace_1280x1024_75deg");
    group.sample_size(20);
    group.bench_function("heightfield_build", |b| {
        b.iter(|| black_box(Heightfield::new(&map, EdgeMode::Clip).expect("field")))
    });
    let field = Heightfield::new(&map, EdgeMode::Clip).expect("field");
    let config = gonio::study::benchmark::paper_trace_config();
    group.throughput(Throughput::Elements(50_000));
    group.bench_function("paper_50k_rays", |b| {
        b.iter(|| black_box(trace(&field, &config).expect("trace")))
    });
    let many = TraceConfig {
        rays: 1_000_000,
        receptor: gonio::trace::Receptor {
            hemisphere: None,
            ..Default::default()
        },
        ..config.clone()
    };
    group.throughput(Throughput::Elements(1_000_000));
    group.sample_size(10);
    group.bench_function("throughput_1M_rays", |b| {
        b.iter(|| black_box(trace(&field, &many).expect("trace")))
    });
    group.finish();
}

criterion_group!(benches, surface_benches, trace_benches);
criterion_main!(benches);
