// uart_session: runs the firmware ELF in simavr and plays a scripted host session on UART0.
//
//   uart_session FIRMWARE.elf SCRIPT DURATION_MS CAPTURE [MOTORS]
//
// SCRIPT has one entry per line (lines starting with '#' and blank lines are skipped):
//
//   <ms> <text>           <text> and a LF are sent to the robot at simulated time <ms>;
//   <ms>-<end> <text>     <text> and a LF are sent again and again, back to back, from <ms> until
//                         <end> (a flood);
//   <ms>-<end> !echo      from <ms> until <end>, every line the firmware sends is also sent back
//                         to it (a link that echoes the robot's output).
//
// Entries go out whole, one line at a time, in this order of priority: a due one-shot line, an
// echoed line, the flood. Bytes go in as fast as simavr's UART takes them, which is the baud
// rate the firmware set (115200: 86.8 us a byte).
//
// Every byte the firmware writes to UART0 goes to the file CAPTURE unchanged (CR LF included).
// With MOTORS, the motor driver's inputs are written there: a line "<us> <left> <right>" at the
// start and whenever they change (sampled every 100 us of simulated time), where <left> and
// <right> are the signed PWM duty, -255..255, that the L298N gets on ENA/IN1/IN2 and ENB/IN3/IN4
// (pins 5/7/8 and 6/9/10 of the sketch): 0 when the enable is low or the two direction inputs
// are equal, positive when IN1 (IN3) is high. A test turns these into wheel speeds with the
// sketch's MAX_WHEEL_SPEED_CM_S.
//
// Simulated time is the CPU cycle count at 16 MHz, so the run is deterministic and independent
// of the host's speed.
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sim_avr.h>
#include <sim_elf.h>
#include <avr_uart.h>

#define MAX_STEPS 1024
#define MAX_TEXT 300
#define ECHO_QUEUE 8192

struct step {
  unsigned long ms, end_ms;  // end_ms > ms: a flood or an echo window
  int echo;
  char text[MAX_TEXT];
};

static struct step steps[MAX_STEPS];
static int nsteps = 0;
static int xoff = 0;
static FILE *capture = NULL;

// The line the firmware is writing, and the echoed lines waiting to go back in.
static char out_line[MAX_TEXT];
static size_t out_len = 0;
static char echo_queue[ECHO_QUEUE];
static size_t echo_len = 0;
static int echo_on = 0;

static void on_output(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  (void)param;
  char c = (char)(value & 0xFF);
  fputc(c, capture);
  if (out_len < sizeof out_line) out_line[out_len++] = c;
  if (c == '\n') {
    // Whole lines only; an echo that cannot keep up drops lines, as a full buffer would.
    if (echo_on && echo_len + out_len <= sizeof echo_queue) {
      memcpy(echo_queue + echo_len, out_line, out_len);
      echo_len += out_len;
    }
    out_len = 0;
  }
}

static void on_xon(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  (void)value;
  (void)param;
  xoff = 0;
}

static void on_xoff(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  (void)value;
  (void)param;
  xoff = 1;
}

static int read_script(const char *path) {
  FILE *f = fopen(path, "r");
  if (!f) {
    perror(path);
    return -1;
  }
  char line[MAX_TEXT + 32];
  while (fgets(line, sizeof line, f)) {
    line[strcspn(line, "\r\n")] = '\0';
    if (line[0] == '#' || line[0] == '\0') continue;
    if (nsteps == MAX_STEPS) {
      fprintf(stderr, "%s: more than %d entries\n", path, MAX_STEPS);
      fclose(f);
      return -1;
    }
    char *rest = NULL;
    unsigned long ms = strtoul(line, &rest, 10);
    unsigned long end_ms = ms;
    if (rest != line && *rest == '-') {
      char *after = NULL;
      end_ms = strtoul(rest + 1, &after, 10);
      rest = after;
    }
    if (rest == line || *rest != ' ' || end_ms < ms) {
      fprintf(stderr, "%s: bad script line: %s\n", path, line);
      fclose(f);
      return -1;
    }
    struct step *s = &steps[nsteps++];
    s->ms = ms;
    s->end_ms = end_ms;
    s->echo = !strcmp(rest + 1, "!echo");
    snprintf(s->text, MAX_TEXT, "%s\n", rest + 1);
  }
  fclose(f);
  return 0;
}

// Data-space addresses on the ATmega2560 (avr/iomxx0_1.h) of what drives the L298N.
#define PORTB_ADDR 0x25
#define PORTE_ADDR 0x2E
#define PORTH_ADDR 0x102
#define TCCR3A_ADDR 0x90
#define OCR3AL_ADDR 0x98
#define TCCR4A_ADDR 0xA0
#define OCR4AL_ADDR 0xA8
#define COM_A1 0x80

static int bit(avr_t *avr, uint16_t addr, int b) { return (avr->data[addr] >> b) & 1; }

// Signed duty of one wheel: the enable's PWM level (OCR when the compare output drives the pin,
// else the pin's level) with the sign of the direction inputs.
static int wheel(avr_t *avr, uint16_t tccr, uint16_t ocr, uint16_t en_port, int en_bit, uint16_t a_port,
                 int a_bit, uint16_t b_port, int b_bit) {
  int duty = (avr->data[tccr] & COM_A1) ? avr->data[ocr] : (bit(avr, en_port, en_bit) ? 255 : 0);
  int dir = bit(avr, a_port, a_bit) - bit(avr, b_port, b_bit);
  return dir * duty;
}

int main(int argc, char **argv) {
  if (argc != 5 && argc != 6) {
    fprintf(stderr, "usage: %s FIRMWARE.elf SCRIPT DURATION_MS CAPTURE [MOTORS]\n", argv[0]);
    return 2;
  }
  if (read_script(argv[2]) != 0) return 2;
  unsigned long duration_ms = strtoul(argv[3], NULL, 10);
  capture = fopen(argv[4], "wb");
  if (!capture) {
    perror(argv[4]);
    return 2;
  }
  FILE *motors = NULL;
  if (argc == 6 && !(motors = fopen(argv[5], "w"))) {
    perror(argv[5]);
    return 2;
  }

  elf_firmware_t fw;
  memset(&fw, 0, sizeof fw);
  if (elf_read_firmware(argv[1], &fw) != 0) {
    fprintf(stderr, "%s: cannot read the ELF\n", argv[1]);
    return 1;
  }
  strcpy(fw.mmcu, "atmega2560");
  fw.frequency = 16000000;
  avr_t *avr = avr_make_mcu_by_name(fw.mmcu);
  if (!avr) return 1;
  avr_init(avr);
  avr_load_firmware(avr, &fw);

  uint32_t flags = 0;
  avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~AVR_UART_FLAG_STDIO;  // no console echo: the bytes go to the capture raw
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_output, NULL);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), on_xon, NULL);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), on_xoff, NULL);
  avr_irq_t *input = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);

  const avr_cycle_count_t cycles_per_ms = fw.frequency / 1000;
  const avr_cycle_count_t cycles_per_sample = fw.frequency / 10000;  // 100 us
  avr_cycle_count_t next_sample = 0;
  int left = 0, right = 0, sampled = 0;
  int next_once = 0;  // the next one-shot entry not yet due or sent
  char sending[MAX_TEXT];
  size_t send_len = 0, sent = 0;
  unsigned long windows_ms = (unsigned long)-1;
  const char *flood = NULL;
  for (;;) {
    int state = avr_run(avr);
    if (state == cpu_Done || state == cpu_Crashed) {
      fprintf(stderr, "uart_session: the firmware stopped (state %d)\n", state);
      break;
    }
    unsigned long now_ms = (unsigned long)(avr->cycle / cycles_per_ms);
    if (now_ms >= duration_ms) break;
    if (motors && avr->cycle >= next_sample) {
      next_sample = avr->cycle + cycles_per_sample;
      int l = wheel(avr, TCCR3A_ADDR, OCR3AL_ADDR, PORTE_ADDR, 3, PORTH_ADDR, 4, PORTH_ADDR, 5);
      int r = wheel(avr, TCCR4A_ADDR, OCR4AL_ADDR, PORTH_ADDR, 3, PORTH_ADDR, 6, PORTB_ADDR, 4);
      if (!sampled || l != left || r != right) {
        fprintf(motors, "%llu %d %d\n", (unsigned long long)(avr->cycle / 16), l, r);
        left = l;
        right = r;
        sampled = 1;
      }
    }
    if (now_ms != windows_ms) {
      // The flood and echo windows open at this millisecond.
      windows_ms = now_ms;
      echo_on = 0;
      flood = NULL;
      for (int i = 0; i < nsteps; i++) {
        struct step *s = &steps[i];
        if (s->end_ms > s->ms && now_ms >= s->ms && now_ms < s->end_ms) {
          if (s->echo) echo_on = 1;
          else flood = s->text;
        }
      }
    }
    if (sent == send_len) {
      // Choose the next whole line to send.
      while (next_once < nsteps && steps[next_once].end_ms > steps[next_once].ms) next_once++;
      size_t eol = 0;
      while (eol < echo_len && echo_queue[eol] != '\n') eol++;
      send_len = sent = 0;
      if (next_once < nsteps && now_ms >= steps[next_once].ms) {
        send_len = strlen(steps[next_once].text);
        memcpy(sending, steps[next_once].text, send_len);
        next_once++;
      } else if (eol < echo_len) {
        send_len = eol + 1;
        memcpy(sending, echo_queue, send_len);
        memmove(echo_queue, echo_queue + send_len, echo_len - send_len);
        echo_len -= send_len;
      } else if (flood) {
        send_len = strlen(flood);
        memcpy(sending, flood, send_len);
      }
    }
    if (sent < send_len && !xoff) avr_raise_irq(input, (uint8_t)sending[sent++]);
  }
  fclose(capture);
  if (motors) fclose(motors);
  return 0;
}
