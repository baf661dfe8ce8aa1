/* Processor-in-the-loop on QEMU's MPS2 boards: the deployed model NAME answers the host's frames over UART0
 * (CMSDK APB UART at 0x40004000; tcpa_fmi.orchestration.deploy.pil).
 *
 * A frame: 0xA5 0x5A, type (1 byte), sequence number (uint32, little-endian), n (1 byte), n doubles
 * (little-endian IEEE), CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) of type .. the last double (uint16, LE).
 *   host -> board: 'O' outputs at the current sample, not advanced; 'S' a step (outputs at t_k, then the state to
 *                  t_k + Ts); 'T' a step, then the outputs after it (a model with state-only outputs); each with
 *                  the N_INPUTS inputs; 'Q' quit (the image exits with 0).
 *   board -> host: 'H' hello after init (N_INPUTS, N_OUTPUTS), 'Y' the outputs (N_OUTPUTS, or 2 N_OUTPUTS after
 *                  'T'), 'E' the step's return code, 'X' a frame received with a bad checksum or size.
 * The board echoes the sequence number of the frame it answers.  Test builds: -DPIL_STALL_AT=k stops answering
 * at sequence k, -DPIL_CORRUPT_AT=k flips a byte of the answer to k, -DPIL_RESET_AT=k resets the board
 * (SYSRESETREQ) on k. */
#include <stdint.h>

#include "semihost.h"
#include "tcpa_NAME.h"

#define UART_DATA (*(volatile uint32_t *)0x40004000u)
#define UART_STATE (*(volatile uint32_t *)0x40004004u)
#define UART_CTRL (*(volatile uint32_t *)0x40004008u)
#define UART_BAUDDIV (*(volatile uint32_t *)0x40004010u)
#define AIRCR (*(volatile uint32_t *)0xE000ED0Cu)
#define MAX_VALUES 64

static tcpa_NAME model;

static void put_byte(uint8_t b) {
    while (UART_STATE & 1u) { /* TX full */
    }
    UART_DATA = b;
}

static uint8_t get_byte(void) {
    while (!(UART_STATE & 2u)) { /* RX empty */
    }
    return (uint8_t)UART_DATA;
}

static uint16_t crc16(uint16_t crc, const uint8_t *p, unsigned n) {
    unsigned i, b;
    for (i = 0; i < n; i++) {
        crc ^= (uint16_t)(p[i] << 8);
        for (b = 0; b < 8; b++) crc = (uint16_t)(crc & 0x8000u ? (crc << 1) ^ 0x1021u : crc << 1);
    }
    return crc;
}

static uint8_t frame[8 + 8 * MAX_VALUES + 2];

static void send(uint8_t type, uint32_t seq, const double *values, unsigned n) {
    unsigned i, len = 6 + 8 * n;
    uint16_t crc;
    const uint8_t *v = (const uint8_t *)values;
    frame[0] = type;
    frame[1] = (uint8_t)seq;
    frame[2] = (uint8_t)(seq >> 8);
    frame[3] = (uint8_t)(seq >> 16);
    frame[4] = (uint8_t)(seq >> 24);
    frame[5] = (uint8_t)n;
    for (i = 0; i < 8 * n; i++) frame[6 + i] = v[i]; /* little-endian, as the host */
    crc = crc16(0xFFFFu, frame, len);
    frame[len] = (uint8_t)crc;
    frame[len + 1] = (uint8_t)(crc >> 8);
#ifdef PIL_CORRUPT_AT
    if (seq == PIL_CORRUPT_AT) frame[6] ^= 0x01u;
#endif
    put_byte(0xA5u);
    put_byte(0x5Au);
    for (i = 0; i < len + 2; i++) put_byte(frame[i]);
}

static double values[MAX_VALUES];

/* The next frame's type, sequence number and count (values[] filled); 0 for a bad frame. */
static uint8_t receive(uint32_t *seq, unsigned *n) {
    unsigned i, len;
    uint16_t crc;
    uint8_t *v = (uint8_t *)values;
    for (;;) { /* sync on 0xA5 0x5A */
        if (get_byte() != 0xA5u) continue;
        if (get_byte() == 0x5Au) break;
    }
    for (i = 0; i < 6; i++) frame[i] = get_byte();
    *seq = (uint32_t)frame[1] | (uint32_t)frame[2] << 8 | (uint32_t)frame[3] << 16 | (uint32_t)frame[4] << 24;
    *n = frame[5];
    if (*n > MAX_VALUES) return 0;
    len = 6 + 8 * *n;
    for (i = 6; i < len + 2; i++) frame[i] = get_byte();
    crc = crc16(0xFFFFu, frame, len);
    if (frame[len] != (uint8_t)crc || frame[len + 1] != (uint8_t)(crc >> 8)) return 0;
    for (i = 0; i < 8 * *n; i++) v[i] = frame[6 + i];
    return frame[0];
}

int main(void) {
    double out[2 * TCPA_NAME_N_OUTPUTS + 1];
    double hello[2] = {TCPA_NAME_N_INPUTS, TCPA_NAME_N_OUTPUTS};
    uint32_t seq;
    unsigned n;
    int code;
    UART_BAUDDIV = 16;
    UART_CTRL = 3; /* TX and RX enabled */
    /* A read of DATA makes QEMU look at the socket again: it stopped polling it while RX was disabled, and
     * enabling RX alone does not wake its main loop (the first frame would wait for an unrelated event). */
    (void)UART_DATA;
    code = tcpa_NAME_init(&model);
    if (code != 0) {
        double c = code;
        send('E', 0, &c, 1);
        return 10 + code;
    }
    send('H', 0, hello, 2);
    for (;;) {
        const uint8_t type = receive(&seq, &n);
        if (type == 'Q') return 0;
#ifdef PIL_STALL_AT
        if (seq == PIL_STALL_AT) for (;;) {
            }
#endif
#ifdef PIL_RESET_AT
        if (seq == PIL_RESET_AT) {
            AIRCR = 0x05FA0004u; /* SYSRESETREQ */
            for (;;) {
            }
        }
#endif
        if ((type != 'O' && type != 'S' && type != 'T') || n != TCPA_NAME_N_INPUTS) {
            send('X', seq, 0, 0);
            continue;
        }
        code = type == 'O' ? tcpa_NAME_outputs(&model, values, out) : tcpa_NAME_step(&model, values, out);
        if (code == 0 && type == 'T') code = tcpa_NAME_outputs(&model, values, out + TCPA_NAME_N_OUTPUTS);
        if (code != 0) {
            double c = code;
            send('E', seq, &c, 1);
            continue;
        }
        send('Y', seq, out, type == 'T' ? 2 * TCPA_NAME_N_OUTPUTS : TCPA_NAME_N_OUTPUTS);
    }
}
