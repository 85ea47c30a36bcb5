//! A world restored from a checkpoint continues bit-identically to an uninterrupted one; a
//! truncated or corrupt checkpoint is refused with a clear error.

use magpile::{Config, PaperSet, World};

fn bits(w: &World) -> Vec<(u64, u64, u64, u64, u64, u64, bool)> {
    w.particles()
        .iter()
        .map(|s| {
            (
                s.id,
                s.x.to_bits(),
                s.y.to_bits(),
                s.vx.to_bits(),
                s.vy.to_bits(),
                s.omega.to_bits(),
                s.frozen,
            )
        })
        .collect()
}

#[test]
fn resumed_runs_are_bit_identical() {
    // f = 6 (dipole list in use), a short insertion interval so grains are in flight, bounce
    // and pile up within the test's 160 000 steps; gentle and side walls exercised too.
    for cfg in [
        Config {
            insertion_interval: 400,
            bottom_length_diameters: 12.0,
            ..Config::paper(PaperSet::A, 6.0)
        },
        Config {
            insertion_interval: 600,
            bottom_length_diameters: 12.0,
            ..Config::paper(PaperSet::C, 2.0)
        },
        // Multiple time steps: the checkpoint at step 80 001 falls inside a refresh interval,
        // so the held forces must be restored.
        Config {
            insertion_interval: 400,
            bottom_length_diameters: 12.0,
            magnetic_refresh_interval: 7,
            dipole_update: magpile::DipoleUpdate::Exact,
            ..Config::paper(PaperSet::A, 10.0)
        },
        // The bounded dipole update: its references, sums and layout are restored.
        Config {
            insertion_interval: 400,
            bottom_length_diameters: 12.0,
            dipole_update: magpile::DipoleUpdate::Bounded,
            ..Config::paper(PaperSet::A, 10.0)
        },
        Config {
            insertion_interval: 600,
            bottom_length_diameters: 12.0,
            ..Config::paper(PaperSet::B, 0.0)
        },
    ] {
        let mut straight = World::new(cfg.clone()).unwrap();
        straight.step(160_000).unwrap();

        let mut first = World::new(cfg).unwrap();
        first.step(80_001).unwrap();
        let saved = first.checkpoint().unwrap();
        drop(first);
        let mut resumed = World::from_checkpoint(&saved).unwrap();
        assert_eq!(resumed.step_count(), 80_001);
        resumed.step(160_000 - 80_001).unwrap();

        assert!(
            straight.outflow_total() > 0,
            "the test must see grains leave"
        );
        assert_eq!(bits(&straight), bits(&resumed));
        assert_eq!(straight.pending_outflow(), resumed.pending_outflow());
        assert_eq!(straight.insertion_stats(), resumed.insertion_stats());
        assert_eq!(straight.contacts().len(), resumed.contacts().len());
        // The restored world checkpoints to the same bytes as the straight one.
        assert_eq!(
            straight.checkpoint().unwrap(),
            resumed.checkpoint().unwrap()
        );
    }
}

#[test]
fn truncated_or_corrupt_checkpoints_are_refused() {
    let mut w = World::new(Config::paper(PaperSet::A, 6.0)).unwrap();
    w.step(20_000).unwrap();
    let good = w.checkpoint().unwrap();
    for cut in [0, 10, 40, good.len() / 3, good.len() - 9, good.len() - 1] {
        let e = World::from_checkpoint(&good[..cut])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("truncated") || e.contains("magic"),
            "cut {cut}: {e}"
        );
    }
    let mut corrupt = good.clone();
    let mid = corrupt.len() / 2;
    corrupt[mid] ^= 0x40;
    let e = World::from_checkpoint(&corrupt).unwrap_err().to_string();
    assert!(e.contains("checksum"), "{e}");
    assert!(World::from_checkpoint(b"hello").is_err());
    // The original still loads.
    World::from_checkpoint(&good).unwrap();
}
