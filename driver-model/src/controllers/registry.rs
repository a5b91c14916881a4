//! [`controllers!`](crate::controllers): from the one list of controllers, everything that enumerates
//! them: [`ControllerKind`](crate::ControllerKind) and its [`ALL`](crate::ControllerKind::ALL),
//! [`DriverSettings`](crate::DriverSettings) with one field per controller's settings, and the dispatch from
//! the driver to the controller it runs (and from the FMU state to the controller's state).

/// Generates the controller enumeration, the settings struct and the dispatch from the list in
/// `controllers/mod.rs`: one line per controller, `Kind = enumeration value, field: Type(Settings);` where
/// `field` is its settings' field in `DriverSettings` and `Type` implements `Controller`.
macro_rules! controllers {
    (
        default: $default:ident;
        $($(#[$doc:meta])* $kind:ident = $value:literal, $field:ident: $driver:ty, $settings:ty;)+
    ) => {
        /// Which controller computes the pedal demand (FMU parameter `controller`, an enumeration); the
        /// discriminants are its values. Generated from the list in `controllers/mod.rs`.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
        #[repr(i32)]
        pub enum ControllerKind {
            $($(#[$doc])* $kind = $value,)+
        }

        impl ControllerKind {
            /// Every controller, in the order of the list (and of its FMU enumeration value): the one list the
            /// FMU's enumeration and parameters, the fuzz targets, the suite's default runs and the docs come from.
            pub const ALL: [ControllerKind; [$(ControllerKind::$kind),+].len()] = [$(ControllerKind::$kind),+];

            /// The FMU enumeration item name (`pid`).
            pub const fn name(self) -> &'static str {
                match self {
                    $(ControllerKind::$kind => <$driver as Controller>::NAME,)+
                }
            }

            /// What the controller is: the FMU enumeration item's description.
            pub const fn description(self) -> &'static str {
                match self {
                    $(ControllerKind::$kind => <$driver as Controller>::DESCRIPTION,)+
                }
            }

            /// The FMU enumeration value.
            pub const fn value(self) -> i32 {
                self as i32
            }

            /// Whether it follows the desired speed (see [`Controller::TRACKS_SPEED`]).
            pub const fn tracks_speed(self) -> bool {
                match self {
                    $(ControllerKind::$kind => <$driver as Controller>::TRACKS_SPEED,)+
                }
            }

            /// Whether it needs a prediction model (see [`Controller::NEEDS_PREDICTION_MODEL`]).
            pub const fn needs_prediction_model(self) -> bool {
                match self {
                    $(ControllerKind::$kind => <$driver as Controller>::NEEDS_PREDICTION_MODEL,)+
                }
            }

            /// Its named variants (see [`Controller::VARIANTS`]).
            pub const fn variants(self) -> &'static [Variant] {
                match self {
                    $(ControllerKind::$kind => <$driver as Controller>::VARIANTS,)+
                }
            }

            /// Its settings' parameters, reached through `H`.
            pub fn parameters<H: SettingsHost>(self) -> Vec<Parameter<H>> {
                match self {
                    $(ControllerKind::$kind => <$settings as ParameterTable>::parameters(),)+
                }
            }
        }

        /// Everything the driver can be told before it starts: the controller, the settings every controller
        /// runs with, and each controller's own (all of them, so that a master can set any parameter whatever the
        /// controller; only the selected one's are used). Generated from the list in `controllers/mod.rs`.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        pub struct DriverSettings {
            /// Which controller drives.
            pub controller: ControllerKind,
            /// What every controller runs with.
            pub common: CommonSettings,
            $(
                #[doc = concat!("The `", stringify!($field), "` controller's settings.")]
                pub $field: $settings,
            )+
        }

        impl DriverSettings {
            /// The defaults, as a constant so that the FMU takes its start values from here.
            pub const DEFAULT: DriverSettings = DriverSettings {
                controller: ControllerKind::$default,
                common: CommonSettings::DEFAULT,
                $($field: <$settings>::DEFAULT,)+
            };

            /// Whether the selected controller runs with the human limits (reaction time, pedal rates, foot
            /// transfer); without them only "one pedal at a time" holds.
            pub fn applies_human_limits(&self) -> bool {
                match self.controller {
                    $(ControllerKind::$kind => self.$field.applies_human_limits(),)+
                }
            }

            /// How far ahead the selected controller aims \[s\]: its own lead, or `reference_lead`.
            pub fn acting_lead_s(&self) -> f64 {
                let own = match self.controller {
                    $(ControllerKind::$kind => self.$field.own_lead_s(),)+
                };
                own.unwrap_or(self.common.reference_lead_s)
            }

            /// How far past the reference lead the selected controller reads the preview, and the FMU variable
            /// that sets it.
            pub(crate) fn preview_past_lead(&self) -> Option<(f64, &'static str)> {
                match self.controller {
                    $(ControllerKind::$kind => self.$field.preview_past_lead(),)+
                }
            }

            /// Each controller's conflict checks, in the order of the list.
            pub(crate) fn controller_conflicts(&self, conflicts: &mut Conflicts<'_>) {
                $(
                    conflicts.set_selected(self.controller == ControllerKind::$kind);
                    self.$field.conflicts(conflicts);
                )+
            }
        }

        /// The controller a driver runs.
        #[derive(Debug, Clone)]
        pub(crate) enum AnyController {
            $($kind(Box<$driver>),)+
        }

        /// A controller's dynamic state in an FMU state.
        #[derive(Debug, Clone, Serialize, Deserialize)]
        pub(crate) enum AnyControllerState {
            $($kind(Box<<$driver as Controller>::State>),)+
        }

        impl AnyController {
            /// The selected controller for these (validated) settings.
            pub(crate) fn new(
                settings: &DriverSettings,
                context: &BuildContext<'_>,
            ) -> Result<Self, SettingsError> {
                Ok(match settings.controller {
                    $(ControllerKind::$kind => {
                        AnyController::$kind(Box::new(<$driver as Controller>::new(settings, context)?))
                    })+
                })
            }

            pub(crate) fn request(&mut self, sample: &Sample<'_>) -> PedalRequest {
                match self {
                    $(AnyController::$kind(controller) => controller.request(sample),)+
                }
            }

            pub(crate) fn applied(&mut self, accelerator_pct: f64, brake_pct: f64) {
                match self {
                    $(AnyController::$kind(controller) => controller.applied(accelerator_pct, brake_pct),)+
                }
            }

            pub(crate) fn reset(&mut self) {
                match self {
                    $(AnyController::$kind(controller) => controller.reset(),)+
                }
            }

            pub(crate) fn warning(&self) -> Option<String> {
                match self {
                    $(AnyController::$kind(controller) => controller.warning(),)+
                }
            }

            pub(crate) fn snapshot(&self) -> AnyControllerState {
                match self {
                    $(AnyController::$kind(controller) => {
                        AnyControllerState::$kind(Box::new(controller.snapshot()))
                    })+
                }
            }

            /// Takes a state of the same controller; `Ok(false)` for a state of another.
            pub(crate) fn restore(&mut self, state: &AnyControllerState) -> Result<bool, String> {
                match (self, state) {
                    $((AnyController::$kind(controller), AnyControllerState::$kind(saved)) => {
                        controller.restore(saved).map(|()| true)
                    })+
                    #[allow(unreachable_patterns)]
                    _ => Ok(false),
                }
            }

            /// The controller, to downcast to its type.
            pub(crate) fn as_any(&self) -> &dyn std::any::Any {
                match self {
                    $(AnyController::$kind(controller) => controller.as_ref(),)+
                }
            }
        }
    };
}
pub(crate) use controllers;
