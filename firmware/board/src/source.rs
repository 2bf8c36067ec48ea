//! Where the eight lengths of a step come from: a [`SensorSource`], read once per loop period.
//!
//! - [`Replay`]: a stream stored in flash (the golden stream of [`crate::golden`]), row by row,
//!   from the start again at its end: bench tests without a neck.
//! - [`AdcEncoders`] (feature `neck`): the example for a board with a neck: the four tendon
//!   encoders `l1..l4` on timers in encoder mode, the four extra length sensors `l5..l8` on the
//!   ADC. Its pins and conversion constants are placeholders for a lab to fill in.

/// A source of the eight lengths `l1..l8`, in mm (the blob's calibration units).
pub trait SensorSource {
    /// The readings of this period. A reading that failed (a sensor that did not answer)
    /// is NaN: the estimator treats that sensor as faulty for this sample.
    fn read(&mut self, readings: &mut [f32; 8]);

    /// For a recorded stream: the row the last [`SensorSource::read`] returned and the rows in
    /// the stream. `None` for live sensors.
    fn position(&self) -> Option<(usize, usize)> {
        None
    }
}

/// A stream in flash, replayed row by row and from the start again at its end.
pub struct Replay {
    rows: &'static [[f32; 8]],
    next: usize,
    last: usize,
}

impl Replay {
    /// Replays `rows` from the first.
    pub fn new(rows: &'static [[f32; 8]]) -> Replay {
        Replay {
            rows,
            next: 0,
            last: 0,
        }
    }

    /// Rows in the stream.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the stream is empty (every reading is then NaN).
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
}

impl SensorSource for Replay {
    fn read(&mut self, readings: &mut [f32; 8]) {
        *readings = self.rows.get(self.next).copied().unwrap_or([f32::NAN; 8]);
        self.last = self.next;
        self.next += 1;
        if self.next >= self.rows.len() {
            self.next = 0;
        }
    }

    fn position(&self) -> Option<(usize, usize)> {
        Some((self.last, self.rows.len()))
    }
}

#[cfg(feature = "neck")]
pub use neck::{AdcEncoders, Parts};

#[cfg(feature = "neck")]
mod neck {
    //! The example on the board's ADC and timer encoders. Placeholder pins (STM32F405RG,
    //! LQFP64; none of them is used by the log's USART2 TX on PA2 or the loop timer TIM5):
    //!
    //! | reading | peripheral | pins |
    //! |---|---|---|
    //! | l1 | TIM1 encoder mode | PA8 (CH1), PA9 (CH2) |
    //! | l2 | TIM3 encoder mode | PB4, PB5 |
    //! | l3 | TIM4 encoder mode | PB6, PB7 |
    //! | l4 | TIM8 encoder mode | PC6, PC7 |
    //! | l5..l8 | ADC1 IN10..IN13 | PC0, PC1, PC2, PC3 |
    //!
    //! Conversion to mm (the placeholders' values; a lab puts its own):
    //! - encoder: `l = ENCODER_ZERO_MM + ENCODER_MM_PER_COUNT · counts`, counts accumulated as
    //!   signed 16-bit differences (no wrap-around at 65,536). 1,024-line encoder read ×4
    //!   (4,096 counts a turn) on a 12 mm spool: π · 12 / 4,096 = 0.009204 mm per count;
    //!   `ENCODER_ZERO_MM`: the tendon length at power-up (the neck homed straight).
    //! - ADC: `l = ADC_ZERO_MM + ADC_MM_PER_COUNT · counts`, 12 bits: a linear potentiometer
    //!   of 150 mm over 0..3.3 V from 50 mm: 150 / 4,095 = 0.03663 mm per count. A reading of 0
    //!   or 4,095 is the converter's rail: the blob's rails (`host-trainer fit`) leave it out
    //!   of the models, not as a fault.

    use stm32f4xx_hal::adc::config::{AdcConfig, SampleTime};
    use stm32f4xx_hal::adc::Adc;
    use stm32f4xx_hal::gpio::{Analog, PA8, PA9, PB4, PB5, PB6, PB7, PC0, PC1, PC2, PC3, PC6, PC7};
    use stm32f4xx_hal::pac::{ADC1, TIM1, TIM3, TIM4, TIM8};
    use stm32f4xx_hal::prelude::*;
    use stm32f4xx_hal::qei::Qei;
    use stm32f4xx_hal::rcc::Rcc;

    use super::SensorSource;

    /// Tendon length at power-up (mm), per encoder.
    pub const ENCODER_ZERO_MM: [f32; 4] = [117.0, 120.0, 81.0, 77.5];
    /// mm per encoder count: π · 12 mm / 4,096 counts.
    pub const ENCODER_MM_PER_COUNT: [f32; 4] = [0.009_204; 4];
    /// Length at ADC count 0 (mm), per sensor.
    pub const ADC_ZERO_MM: [f32; 4] = [50.0; 4];
    /// mm per ADC count: 150 mm / 4,095.
    pub const ADC_MM_PER_COUNT: [f32; 4] = [0.036_63; 4];

    /// The four encoders and four ADC channels.
    pub struct AdcEncoders {
        enc1: Qei<TIM1>,
        enc2: Qei<TIM3>,
        enc3: Qei<TIM4>,
        enc4: Qei<TIM8>,
        last: [u16; 4],
        counts: [i32; 4],
        adc: Adc<ADC1>,
        pins: (PC0<Analog>, PC1<Analog>, PC2<Analog>, PC3<Analog>),
    }

    /// The peripherals and pins the example takes.
    pub struct Parts {
        pub tim1: TIM1,
        pub tim3: TIM3,
        pub tim4: TIM4,
        pub tim8: TIM8,
        pub adc1: ADC1,
        pub enc1: (PA8, PA9),
        pub enc2: (PB4, PB5),
        pub enc3: (PB6, PB7),
        pub enc4: (PC6, PC7),
        pub adc: (PC0, PC1, PC2, PC3),
    }

    impl AdcEncoders {
        /// Sets up the encoders (counting from 0 at power-up) and the ADC.
        pub fn new(p: Parts, rcc: &mut Rcc) -> AdcEncoders {
            AdcEncoders {
                enc1: Qei::new(p.tim1, p.enc1, rcc),
                enc2: Qei::new(p.tim3, p.enc2, rcc),
                enc3: Qei::new(p.tim4, p.enc3, rcc),
                enc4: Qei::new(p.tim8, p.enc4, rcc),
                last: [0; 4],
                counts: [0; 4],
                adc: Adc::new(p.adc1, true, AdcConfig::default(), rcc),
                pins: (
                    p.adc.0.into_analog(),
                    p.adc.1.into_analog(),
                    p.adc.2.into_analog(),
                    p.adc.3.into_analog(),
                ),
            }
        }
    }

    impl SensorSource for AdcEncoders {
        fn read(&mut self, readings: &mut [f32; 8]) {
            let now = [
                self.enc1.count(),
                self.enc2.count(),
                self.enc3.count(),
                self.enc4.count(),
            ];
            for (((count, last), n), out) in self
                .counts
                .iter_mut()
                .zip(self.last.iter_mut())
                .zip(now)
                .zip(readings.iter_mut())
            {
                *count = count.wrapping_add(i32::from(n.wrapping_sub(*last) as i16));
                *last = n;
                *out = *count as f32;
            }
            let t = SampleTime::Cycles_84;
            let adc = [
                self.adc.convert(&self.pins.0, t),
                self.adc.convert(&self.pins.1, t),
                self.adc.convert(&self.pins.2, t),
                self.adc.convert(&self.pins.3, t),
            ];
            for (out, (zero, per)) in readings
                .iter_mut()
                .take(4)
                .zip(ENCODER_ZERO_MM.iter().zip(ENCODER_MM_PER_COUNT))
            {
                *out = zero + per * *out;
            }
            for (out, (counts, (zero, per))) in readings
                .iter_mut()
                .skip(4)
                .zip(adc.iter().zip(ADC_ZERO_MM.iter().zip(ADC_MM_PER_COUNT)))
            {
                *out = zero + per * f32::from(*counts);
            }
        }
    }
}
