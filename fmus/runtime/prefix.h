/* Function prefixes: the sources of several FMUs compiled into one program (FMI 2.0 section 2.1.1,
 * FMI 3.0 section 2.2.1).  An importer that links source FMUs together compiles each FMU's sources with
 * -DFMI2_FUNCTION_PREFIX=<Name>_ (FMI 2.0) or -DFMI3_FUNCTION_PREFIX=<Name>_ (FMI 3.0): the FMI functions
 * are then <Name>_fmi2DoStep, <Name>_fmi3DoStep, ..., and every other name with external linkage in the
 * runtime and the model (the hooks, the variable table, the runtime's services) is renamed here the same way,
 * <Name>_model_configure, <Name>_TCPA_VARIABLES, ..., so that no two FMUs define the same symbol.
 *
 * fmi3Functions.h applies FMI3_FUNCTION_PREFIX itself; FMPy's copy of fmi2Functions.h, which the build
 * ships, defines fmi2FullName to add no prefix, so with FMI2_FUNCTION_PREFIX it is redefined below, as the
 * standard's header defines it (fmi2_runtime.c includes fmi2Functions.h before this header).
 *
 * Without a prefix nothing is renamed: the binaries export the standard fmi2* / fmi3* names and nothing
 * else (-fvisibility=hidden).  Every file of the runtime includes this header first (through runtime.h or
 * tcpa_math.h).
 */
#ifndef TCPA_PREFIX_H
#define TCPA_PREFIX_H

#if defined(FMI2_FUNCTION_PREFIX)
#define TCPA_PREFIX FMI2_FUNCTION_PREFIX
#elif defined(FMI3_FUNCTION_PREFIX)
#define TCPA_PREFIX FMI3_FUNCTION_PREFIX
#endif

#ifdef TCPA_PREFIX
#define TCPA_PASTE(a, b) a##b
#define TCPA_PASTE_EXPANDED(a, b) TCPA_PASTE(a, b)
/* name with the prefix: TCPA_NAME(model_configure) is <Name>_model_configure */
#define TCPA_NAME(name) TCPA_PASTE_EXPANDED(TCPA_PREFIX, name)

#if defined(FMI2_FUNCTION_PREFIX) && defined(fmi2Functions_h)
#undef fmi2FullName
#define fmi2FullName(name) TCPA_PASTE_EXPANDED(FMI2_FUNCTION_PREFIX, name)
#endif

/* runtime.h: the model's variable table (model_interface.c) and hooks (model.c) */
#define TCPA_VARIABLES TCPA_NAME(TCPA_VARIABLES)
#define TCPA_N_VARIABLES TCPA_NAME(TCPA_N_VARIABLES)
#define tcpa_set_start_values TCPA_NAME(tcpa_set_start_values)
#define MODEL_STATE_SIZE TCPA_NAME(MODEL_STATE_SIZE)
#define model_configure TCPA_NAME(model_configure)
#define model_restart TCPA_NAME(model_restart)
#define model_outputs TCPA_NAME(model_outputs)
#define model_feedthrough_outputs TCPA_NAME(model_feedthrough_outputs)
#define model_advance TCPA_NAME(model_advance)
#define model_sample_period TCPA_NAME(model_sample_period)
#define model_get_states TCPA_NAME(model_get_states)
#define model_set_states TCPA_NAME(model_set_states)
#define model_derivatives TCPA_NAME(model_derivatives)
#define model_event_indicators TCPA_NAME(model_event_indicators)
#define model_event TCPA_NAME(model_event)
#define model_me_outputs TCPA_NAME(model_me_outputs)
#define model_instantiate TCPA_NAME(model_instantiate)
#define model_reset TCPA_NAME(model_reset)
#define model_free TCPA_NAME(model_free)
/* runtime.h: the runtime's services to the model (instance.c) */
#define tcpa_log_error TCPA_NAME(tcpa_log_error)
#define tcpa_log_info TCPA_NAME(tcpa_log_info)
#define tcpa_invalid_parameter TCPA_NAME(tcpa_invalid_parameter)
#define tcpa_not_finite_problems TCPA_NAME(tcpa_not_finite_problems)
#define tcpa_sample_event TCPA_NAME(tcpa_sample_event)
/* instance.h: the instance behind the FMI faces (instance.c) */
#define tcpa_refuse TCPA_NAME(tcpa_refuse)
#define tcpa_instantiate TCPA_NAME(tcpa_instantiate)
#define tcpa_free_instance TCPA_NAME(tcpa_free_instance)
#define tcpa_reset TCPA_NAME(tcpa_reset)
#define tcpa_set_start_time TCPA_NAME(tcpa_set_start_time)
#define tcpa_exit_initialization TCPA_NAME(tcpa_exit_initialization)
#define tcpa_set TCPA_NAME(tcpa_set)
#define tcpa_get TCPA_NAME(tcpa_get)
#define tcpa_recompute_outputs TCPA_NAME(tcpa_recompute_outputs)
#define tcpa_store_string TCPA_NAME(tcpa_store_string)
#define tcpa_do_step TCPA_NAME(tcpa_do_step)
#define tcpa_update_discrete_states TCPA_NAME(tcpa_update_discrete_states)
#define tcpa_set_time TCPA_NAME(tcpa_set_time)
#define tcpa_set_states TCPA_NAME(tcpa_set_states)
#define tcpa_get_states TCPA_NAME(tcpa_get_states)
#define tcpa_get_nominals TCPA_NAME(tcpa_get_nominals)
#define tcpa_get_derivatives TCPA_NAME(tcpa_get_derivatives)
#define tcpa_get_event_indicators TCPA_NAME(tcpa_get_event_indicators)
#define tcpa_fmu_state_size TCPA_NAME(tcpa_fmu_state_size)
#define tcpa_get_fmu_state TCPA_NAME(tcpa_get_fmu_state)
#define tcpa_set_fmu_state TCPA_NAME(tcpa_set_fmu_state)
#define tcpa_free_fmu_state TCPA_NAME(tcpa_free_fmu_state)
#define tcpa_serialize_fmu_state TCPA_NAME(tcpa_serialize_fmu_state)
#define tcpa_deserialize_fmu_state TCPA_NAME(tcpa_deserialize_fmu_state)
/* tcpa_math.h: the numerics (tcpa_math.c) */
#define tcpa_zoh_problem TCPA_NAME(tcpa_zoh_problem)
#define tcpa_zoh_discretize TCPA_NAME(tcpa_zoh_discretize)
#define tcpa_lti_realize TCPA_NAME(tcpa_lti_realize)
#define tcpa_lti_discretize TCPA_NAME(tcpa_lti_discretize)
#define tcpa_realize TCPA_NAME(tcpa_realize)
#define tcpa_expm TCPA_NAME(tcpa_expm)
#define tcpa_lti_output TCPA_NAME(tcpa_lti_output)
#define tcpa_lti_step TCPA_NAME(tcpa_lti_step)
#define tcpa_lti_derivative TCPA_NAME(tcpa_lti_derivative)
#define tcpa_noise_seed TCPA_NAME(tcpa_noise_seed)
#define tcpa_noise_gauss TCPA_NAME(tcpa_noise_gauss)
#define tcpa_format_number TCPA_NAME(tcpa_format_number)
/* lti_block.h: the linear block (lti_block.c) */
#define tcpa_damped_problems TCPA_NAME(tcpa_damped_problems)
#define tcpa_discretize TCPA_NAME(tcpa_discretize)
#define tcpa_lti_block_configure TCPA_NAME(tcpa_lti_block_configure)
#define tcpa_lti_block_rest TCPA_NAME(tcpa_lti_block_rest)
#define tcpa_lti_block_output TCPA_NAME(tcpa_lti_block_output)
#define tcpa_lti_block_advance TCPA_NAME(tcpa_lti_block_advance)
#define tcpa_lti_block_derivatives TCPA_NAME(tcpa_lti_block_derivatives)
#define tcpa_lti_block_get_states TCPA_NAME(tcpa_lti_block_get_states)
#define tcpa_lti_block_set_states TCPA_NAME(tcpa_lti_block_set_states)
#endif

#endif
