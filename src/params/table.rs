//! The parameter table: every parameter the vehicle has, declared once with its
//! type, default, range, units and a one-line description (ArduPilot style).
//! Names follow ArduSub where ArduSub has the same parameter. Retired names are
//! never reused for another meaning.

use super::ParamError;
use mavlink::dialects::ardupilotmega::MavParamType;

/// How a parameter's value is typed on the wire (PARAM_VALUE.param_type).
/// Integers travel as a float holding the integer value, as ArduPilot sends them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    Int8,
    Int16,
    Int32,
    Float,
}

impl Param {
    /// The parameter's declaration.
    pub fn def(self) -> &'static ParamDef {
        &PARAMS[self as usize]
    }

    /// Its name on the wire.
    pub fn name(self) -> &'static str {
        self.def().name
    }
}

impl ParamKind {
    pub fn mav_type(self) -> MavParamType {
        match self {
            ParamKind::Int8 => MavParamType::MAV_PARAM_TYPE_INT8,
            ParamKind::Int16 => MavParamType::MAV_PARAM_TYPE_INT16,
            ParamKind::Int32 => MavParamType::MAV_PARAM_TYPE_INT32,
            ParamKind::Float => MavParamType::MAV_PARAM_TYPE_REAL32,
        }
    }
}

/// One parameter's declaration.
#[derive(Debug)]
pub struct ParamDef {
    /// Name as it appears on the wire and in `.parm` files (at most 16 chars).
    pub name: &'static str,
    /// Wire type.
    pub kind: ParamKind,
    /// Value when no file sets it.
    pub default: f32,
    /// Smallest accepted value.
    pub min: f32,
    /// Largest accepted value.
    pub max: f32,
    /// Units of the value ("" when it has none).
    pub units: &'static str,
    /// One line saying what it does.
    pub description: &'static str,
}

impl ParamDef {
    /// The value as it would be stored, or why it is refused.
    pub fn check(&self, value: f32) -> Result<f32, ParamError> {
        if !value.is_finite() {
            return Err(ParamError::NotFinite {
                name: self.name,
                value,
            });
        }
        if self.kind != ParamKind::Float && value.fract() != 0.0 {
            return Err(ParamError::NotInteger {
                name: self.name,
                value,
            });
        }
        if value < self.min || value > self.max {
            return Err(ParamError::OutOfRange {
                name: self.name,
                value,
                min: self.min,
                max: self.max,
            });
        }
        Ok(value)
    }
}

macro_rules! params {
    ($( $id:ident, $kind:ident, $default:expr, $min:expr, $max:expr, $units:literal, $desc:literal; )*) => {
        /// A handle on one parameter: its index in [`PARAMS`]. Code reads
        /// parameters through these, so a misspelt name does not compile and
        /// a read is an array index, never a string search.
        #[allow(non_camel_case_types)]
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[repr(usize)]
        pub enum Param {
            $( $id, )*
        }

        /// Every parameter, in the order PARAM_VALUE indexes them (the
        /// order of [`Param`]).
        pub static PARAMS: &[ParamDef] = &[
            $( ParamDef {
                name: stringify!($id),
                kind: ParamKind::$kind,
                default: $default,
                min: $min,
                max: $max,
                units: $units,
                description: $desc,
            }, )*
        ];
    };
}

// The main table; ArduSub's gamepad, ACRO and ground-station parameters
// (`table_ardusub.rs`) follow it.
with_ardusub_params! {
    SYSID_THISMAV, Int16, 1.0, 1.0, 255.0, "",
        "MAVLink system id of this vehicle (applies at the next start)";
    MOT_PWM_MIN, Int16, 1100.0, 1000.0, 1500.0, "PWM",
        "Lowest pulse sent to any thruster (full reverse)";
    MOT_PWM_MAX, Int16, 1900.0, 1500.0, 2000.0, "PWM",
        "Highest pulse sent to any thruster (full forward)";
    MOT_1_DIRECTION, Int8, 1.0, -1.0, 1.0, "",
        "Port rear thruster direction: 1 normal, -1 reversed (0 is treated as 1)";
    MOT_2_DIRECTION, Int8, 1.0, -1.0, 1.0, "",
        "Starboard rear thruster direction: 1 normal, -1 reversed (0 is treated as 1)";
    MOT_3_DIRECTION, Int8, 1.0, -1.0, 1.0, "",
        "Vertical thruster direction: 1 normal, -1 reversed (0 is treated as 1)";
    JS_GAIN_DEFAULT, Float, 0.5, 0.1, 1.0, "",
        "Pilot gain: fraction of full thrust that full stick deflection commands";
    ARMING_CHECK, Int8, 1.0, 0.0, 1.0, "",
        "1: refuse to arm without a fresh attitude from the board; 0: arm regardless";
    YAW_KP, Float, 260.0, 0.0, 2000.0, "PWM/rad",
        "Heading hold proportional gain (the paper's GA-tuned kp)";
    YAW_KI, Float, 70.0, 0.0, 2000.0, "PWM/rad/s",
        "Heading hold integral gain (the paper's GA-tuned ki)";
    YAW_IMAX, Float, 200.0, 0.0, 400.0, "PWM",
        "Largest integral term of the heading controller";
    YAW_RATE_MAX, Float, 45.0, 1.0, 180.0, "deg/s",
        "STABILIZE: yaw rate commanded by full yaw stick";
    YAW_DZ, Float, 0.05, 0.0, 0.5, "",
        "STABILIZE: yaw stick dead zone, fraction of full deflection";
    THR_LIMIT, Float, 400.0, 10.0, 400.0, "PWM",
        "Largest differential PWM the heading controller commands";
    YAW_BRK_P, Float, 1000.0, 0.0, 2000.0, "PWM/(rad/s)",
        "STABILIZE: after a yaw stick release, the brake's zero-rate loop proportional gain (then the heading it stops at is held)";
    YAW_BRK_I, Float, 900.0, 0.0, 5000.0, "PWM/rad",
        "STABILIZE: the brake's zero-rate loop integral gain";
    YAW_INPUT_TC, Float, 0.35, 0.0, 5.0, "s",
        "Heading hold (YAW_CTRL 0): time constant of the shaping of a commanded heading (GUIDED's CONDITION_YAW and attitude targets reach the PI through 1/(tc s + 1)^2, so a step is taken as a smooth turn); 0 flies the paper's loop unshaped";
    SURF_PWM, Float, 200.0, 0.0, 400.0, "PWM",
        "SURFACE: upward thrust of the vertical thruster, offset from neutral";
    FS_GCS_ENABLE, Int8, 2.0, 0.0, 4.0, "",
        "GCS contact loss while armed: 0 off, 1 warn, 2 disarm, 3 hold heading (STABILIZE), 4 surface";
    FS_GCS_TIMEOUT, Float, 5.0, 0.1, 120.0, "s",
        "Time without GCS contact (heartbeat, pilot input, command) before the GCS failsafe acts";
    FS_PILOT_INPUT, Int8, 2.0, 0.0, 2.0, "",
        "Pilot input loss in a mode the sticks drive (MANUAL, STABILIZE, ACRO, ALT_HOLD): 0 neutral only, 1 warn, 2 disarm";
    FS_PILOT_TIMEOUT, Float, 3.0, 0.1, 3.0, "s",
        "Pilot input older than this is replaced by neutral controls, then FS_PILOT_INPUT acts";
    BRD_TIMEOUT_MS, Int16, 500.0, 100.0, 5000.0, "ms",
        "Board silence after which its sensors are unhealthy and heading hold gives way to MANUAL";
    BATT_LOW_VOLT, Float, 10.5, 0.0, 60.0, "V",
        "Supply voltage below which (for BATT_LOW_TIMER) the low-voltage failsafe trips; 0 disables";
    BATT_LOW_TIMER, Int8, 10.0, 0.0, 120.0, "s",
        "Time the supply must stay below BATT_LOW_VOLT before the failsafe trips (and above it to clear)";
    BATT_FS_LOW_ACT, Int8, 0.0, 0.0, 3.0, "",
        "Low supply voltage while armed: 0 warn only, 2 disarm, 3 surface (ArduSub's values; 1 acts as 0)";
    BATT_MONITOR, Int8, 3.0, 3.0, 3.0, "",
        "fixed: 3, analog voltage only (the board measures the tether supply; QGC's power page reads it)";
    BATT_CAPACITY, Int32, 0.0, 0.0, 0.0, "mAh",
        "fixed: 0, the vehicle is powered through the tether and has no battery capacity";
    BATT_LOW_MAH, Int32, 0.0, 0.0, 0.0, "mAh",
        "fixed: 0, no capacity failsafe (the supply is the tether; BATT_LOW_VOLT guards it)";
    TURB_NTU_A2, Float, -1120.4, -100000.0, 100000.0, "NTU/V^2",
        "Turbidity calibration: NTU = A2 V^2 + A1 V + A0 of the sensor's volts (default: DFRobot SEN0189's curve)";
    TURB_NTU_A1, Float, 5742.3, -100000.0, 100000.0, "NTU/V",
        "Turbidity calibration, linear coefficient (see TURB_NTU_A2)";
    TURB_NTU_A0, Float, -4352.9, -100000.0, 100000.0, "NTU",
        "Turbidity calibration, constant (see TURB_NTU_A2); NTU below 0 is reported as 0";
}
