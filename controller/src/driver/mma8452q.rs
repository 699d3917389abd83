//! NXP MMA8452Q three-axis accelerometer over I2C: probe, configure, read 12-bit samples.

use embedded_hal::i2c::I2c;

/// Registers used.
pub mod reg {
    /// Status (data ready bits).
    pub const STATUS: u8 = 0x00;
    /// First output register; X, Y, Z MSB/LSB follow.
    pub const OUT_X_MSB: u8 = 0x01;
    /// Device identification.
    pub const WHO_AM_I: u8 = 0x0D;
    /// Full-scale range.
    pub const XYZ_DATA_CFG: u8 = 0x0E;
    /// Output data rate and the ACTIVE bit.
    pub const CTRL_REG1: u8 = 0x2A;
    /// Oversampling mode.
    pub const CTRL_REG2: u8 = 0x2B;
}

/// What `WHO_AM_I` reads on an MMA8452Q.
pub const DEVICE_ID: u8 = 0x2A;

/// I2C address, set by the SA0 pin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Address {
    /// SA0 low: 0x1C.
    Sa0Low,
    /// SA0 high: 0x1D (the usual breakout default).
    Sa0High,
}

impl Address {
    /// The 7-bit address.
    pub fn addr(self) -> u8 {
        match self {
            Address::Sa0Low => 0x1C,
            Address::Sa0High => 0x1D,
        }
    }
}

/// Full-scale range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Range {
    /// +-2 g (1024 counts/g).
    G2,
    /// +-4 g (512 counts/g).
    G4,
    /// +-8 g (256 counts/g).
    G8,
}

impl Range {
    fn bits(self) -> u8 {
        match self {
            Range::G2 => 0b00,
            Range::G4 => 0b01,
            Range::G8 => 0b10,
        }
    }

    /// Full scale (g).
    pub fn g(self) -> u32 {
        match self {
            Range::G2 => 2,
            Range::G4 => 4,
            Range::G8 => 8,
        }
    }

    /// The range of full scale `g`, if the sensor has one.
    pub fn from_g(g: u64) -> Option<Self> {
        match g {
            2 => Some(Range::G2),
            4 => Some(Range::G4),
            8 => Some(Range::G8),
            _ => None,
        }
    }

    /// Counts per g of the 12-bit output.
    pub fn counts_per_g(self) -> f32 {
        match self {
            Range::G2 => 1024.0,
            Range::G4 => 512.0,
            Range::G8 => 256.0,
        }
    }
}

/// In files, a range is its full scale in g: `2`, `4` or `8`.
#[cfg(feature = "serde")]
impl serde::Serialize for Range {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u32(self.g())
    }
}

/// In a schema: one of the integers 2, 4, 8.
#[cfg(feature = "schemars")]
impl schemars::JsonSchema for Range {
    fn schema_name() -> alloc::borrow::Cow<'static, str> {
        "Range".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "Full scale (g): 2, 4 or 8, the MMA8452Q's ranges.",
            "type": "integer",
            "enum": [2, 4, 8]
        })
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for Range {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Range;
            fn expecting(&self, f: &mut core::fmt::Formatter) -> core::fmt::Result {
                f.write_str("2, 4 or 8 (the MMA8452Q's full scales, in g)")
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Range, E> {
                Range::from_g(v).ok_or_else(|| E::invalid_value(serde::de::Unexpected::Unsigned(v), &self))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Range, E> {
                u64::try_from(v)
                    .ok()
                    .and_then(Range::from_g)
                    .ok_or_else(|| E::invalid_value(serde::de::Unexpected::Signed(v), &self))
            }
        }
        d.deserialize_u64(V)
    }
}

/// Which sensor axis is tangent to the link, and its sign.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TangentAxis {
    /// +X.
    X,
    /// -X.
    NegX,
    /// +Y.
    Y,
    /// -Y.
    NegY,
    /// +Z.
    Z,
    /// -Z.
    NegZ,
}

/// Configuration applied by [`Mma8452q::init`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Config {
    /// Full scale. (default: 2 g)
    pub range: Range,
    /// The axis tangent to the link. (default: +X)
    pub tangent: TangentAxis,
}

impl Default for Config {
    fn default() -> Self {
        Self { range: Range::G2, tangent: TangentAxis::X }
    }
}

/// Errors, one per cause.
#[derive(Debug, PartialEq, Eq)]
pub enum Error<E> {
    /// The bus failed.
    Comm(E),
    /// `WHO_AM_I` did not read 0x2A: not an MMA8452Q (or not the one expected).
    WrongDevice(u8),
}

/// Standard gravity (m/s^2).
pub const G0: f32 = 9.80665;

/// The driver. Owns the bus; [`Mma8452q::destroy`] gives it back.
#[derive(Debug)]
pub struct Mma8452q<I2C> {
    i2c: I2C,
    address: u8,
    config: Config,
}

impl<I2C: I2c> Mma8452q<I2C> {
    /// Takes the bus; talks to nothing yet.
    pub fn new(i2c: I2C, address: Address) -> Self {
        Self { i2c, address: address.addr(), config: Config::default() }
    }

    /// Gives the bus back.
    pub fn destroy(self) -> I2C {
        self.i2c
    }

    fn read_reg(&mut self, reg: u8) -> Result<u8, Error<I2C::Error>> {
        let mut b = [0u8];
        self.i2c.write_read(self.address, &[reg], &mut b).map_err(Error::Comm)?;
        Ok(b[0])
    }

    fn write_reg(&mut self, reg: u8, value: u8) -> Result<(), Error<I2C::Error>> {
        self.i2c.write(self.address, &[reg, value]).map_err(Error::Comm)
    }

    /// Probes `WHO_AM_I`, then: standby, range, high-resolution oversampling, 800 Hz, active.
    pub fn init(&mut self, config: Config) -> Result<(), Error<I2C::Error>> {
        let id = self.read_reg(reg::WHO_AM_I)?;
        if id != DEVICE_ID {
            return Err(Error::WrongDevice(id));
        }
        // Registers can only be changed in standby (ACTIVE = 0).
        self.write_reg(reg::CTRL_REG1, 0x00)?;
        self.write_reg(reg::XYZ_DATA_CFG, config.range.bits())?;
        // MODS = 10: high resolution.
        self.write_reg(reg::CTRL_REG2, 0x02)?;
        // DR = 000 (800 Hz), F_READ = 0 (12-bit reads), ACTIVE = 1.
        self.write_reg(reg::CTRL_REG1, 0x01)?;
        self.config = config;
        Ok(())
    }

    /// The three axes as signed 12-bit counts (left-justified in MSB:LSB).
    pub fn read_counts(&mut self) -> Result<[i16; 3], Error<I2C::Error>> {
        let mut b = [0u8; 6];
        self.i2c.write_read(self.address, &[reg::OUT_X_MSB], &mut b).map_err(Error::Comm)?;
        let axis = |i: usize| (i16::from_be_bytes([b[2 * i], b[2 * i + 1]])) >> 4;
        Ok([axis(0), axis(1), axis(2)])
    }

    /// Acceleration along the axis tangent to the link (m/s^2).
    pub fn read_tangential_mps2(&mut self) -> Result<f32, Error<I2C::Error>> {
        let c = self.read_counts()?;
        let (i, s) = match self.config.tangent {
            TangentAxis::X => (0, 1.0),
            TangentAxis::NegX => (0, -1.0),
            TangentAxis::Y => (1, 1.0),
            TangentAxis::NegY => (1, -1.0),
            TangentAxis::Z => (2, 1.0),
            TangentAxis::NegZ => (2, -1.0),
        };
        Ok(s * c[i] as f32 / self.config.range.counts_per_g() * G0)
    }
}
