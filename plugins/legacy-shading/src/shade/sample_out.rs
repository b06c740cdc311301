//! Where shaded samples go, in tile order: the cursor over (pixel, sample) and the output
//! of colours, validity and the capture's per-pixel records.

use raystage_core::Rgb;

use raystage_engine::Counters;

/// The pixel and local sample of the next sample to shade, in tile order.
pub(super) struct SampleCursor {
    pub(super) i: usize,
    pub(super) s: u32,
    pub(super) spp: u32,
}

impl SampleCursor {
    /// Moves past `n` samples.
    #[inline]
    pub(super) fn skip(&mut self, n: usize) {
        // No division: a bundle spans few pixels unless they have few samples.
        self.s += n as u32;
        while self.s >= self.spp {
            (self.i, self.s) = (self.i + 1, self.s - self.spp);
        }
    }

    /// The next sample's pixel (in the tile) and local sample index.
    #[inline]
    pub(super) fn next(&mut self) -> (usize, u32) {
        let at = (self.i, self.s);
        self.s += 1;
        if self.s == self.spp {
            (self.i, self.s) = (self.i + 1, 0);
        }
        at
    }
}

/// Where shaded samples go: the tile's sample and validity buffers, and (capture mode) each
/// pixel's light samples, deepest bounce and primary lighting, pushed when its last sample
/// is finished.
pub(super) struct SampleOut<'a> {
    samples: &'a mut Vec<Rgb>,
    valid: &'a mut Vec<bool>,
    capture: Option<&'a mut raystage_engine::CaptureBuffers>,
    spp: u32,
    /// The current pixel's deepest bounce, lighting and light samples so far.
    deepest: u32,
    direct: Rgb,
    light_samples: u64,
}

impl<'a> SampleOut<'a> {
    /// Output into the tile's sample and validity buffers (and its capture, if any), for
    /// pixels of `spp` samples.
    pub(super) fn new(
        samples: &'a mut Vec<Rgb>,
        valid: &'a mut Vec<bool>,
        capture: Option<&'a mut raystage_engine::CaptureBuffers>,
        spp: u32,
    ) -> Self {
        Self {
            samples,
            valid,
            capture,
            spp,
            deepest: 0,
            direct: Rgb::ZERO,
            light_samples: 0,
        }
    }

    /// The next sample's colour slot. The colour is written into it directly: returned by
    /// value and then pushed, it was copied in wider pieces just after being written (a
    /// store-forwarding stall per sample).
    #[inline]
    pub(super) fn slot(&mut self) -> &mut Rgb {
        self.samples.push(Rgb::ZERO);
        self.samples.last_mut().expect("just pushed")
    }

    /// Whether the capture's per-pixel records are kept (then samples go one by one through
    /// [`SampleOut::finish`]).
    #[inline]
    pub(super) fn capturing(&self) -> bool {
        self.capture.is_some()
    }

    /// The next `n` samples' colours from lanes (outside capture mode): [`SampleOut::slot`]
    /// and [`SampleOut::finish`] for each, without their per-sample records.
    #[inline]
    pub(super) fn push_lanes(
        &mut self,
        col: &raystage_core::Lanes3,
        n: usize,
        counters: &mut Counters,
    ) {
        debug_assert!(!self.capturing());
        let mut ok = [false; raystage_core::LANES];
        for (l, ok) in ok.iter_mut().enumerate() {
            *ok = col[0][l].is_finite() & col[1][l].is_finite() & col[2][l].is_finite();
        }
        let ok = &ok[..n];
        counters.nonfinite_dropped += ok.iter().filter(|&&x| !x).count() as u64;
        self.samples.extend(ok.iter().enumerate().map(|(l, &ok)| {
            if ok {
                Rgb::new(col[0][l], col[1][l], col[2][l])
            } else {
                Rgb::ZERO
            }
        }));
        self.valid.extend_from_slice(ok);
    }

    /// Finishes the sample just written into [`SampleOut::slot`], which took `light_samples`
    /// light samples (a non-finite colour is dropped to zero and counted).
    #[inline]
    pub(super) fn finish(
        &mut self,
        deepest: u32,
        direct: Option<Rgb>,
        light_samples: u64,
        counters: &mut Counters,
    ) {
        let c = self.samples.last_mut().expect("slot taken");
        let ok = c.is_finite();
        if !ok {
            counters.nonfinite_dropped += 1;
            *c = Rgb::ZERO;
        }
        self.valid.push(ok);
        if let Some(cap) = &mut self.capture {
            self.deepest = self.deepest.max(deepest);
            if let Some(d) = direct {
                self.direct = d;
            }
            self.light_samples += light_samples;
            if self.samples.len().is_multiple_of(self.spp as usize) {
                cap.light_samples.push(self.light_samples as u32);
                cap.reflection_depth.push(self.deepest.min(255) as u8);
                cap.direct.push(self.direct.as_vec3().to_array());
                (self.deepest, self.direct, self.light_samples) = (0, Rgb::ZERO, 0);
            }
        }
    }
}
