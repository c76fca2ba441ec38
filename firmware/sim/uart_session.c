// uart_session: runs the firmware ELF in simavr and plays a scripted host session on UART0.
//
//   uart_session FIRMWARE.elf SCRIPT DURATION_MS CAPTURE
//
// SCRIPT has one command per line, "<ms> <text>": <text> and a LF are sent to the robot at
// simulated time <ms> (lines starting with '#' and blank lines are skipped). Every byte the
// firmware writes to UART0 goes to the file CAPTURE unchanged (CR LF included). Simulated time is the CPU
// cycle count at 16 MHz, so the run is deterministic and independent of the host's speed.
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sim_avr.h>
#include <sim_elf.h>
#include <avr_uart.h>

#define MAX_STEPS 256
#define MAX_TEXT 300

struct step {
  unsigned long ms;
  char text[MAX_TEXT];
};

static struct step steps[MAX_STEPS];
static int nsteps = 0;
static int xoff = 0;
static FILE *capture = NULL;

static void on_output(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  (void)param;
  fputc((int)(value & 0xFF), capture);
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
  while (fgets(line, sizeof line, f) && nsteps < MAX_STEPS) {
    line[strcspn(line, "\r\n")] = '\0';
    if (line[0] == '#' || line[0] == '\0') continue;
    char *rest = NULL;
    unsigned long ms = strtoul(line, &rest, 10);
    if (rest == line || *rest != ' ') {
      fprintf(stderr, "%s: bad script line: %s\n", path, line);
      fclose(f);
      return -1;
    }
    steps[nsteps].ms = ms;
    snprintf(steps[nsteps].text, MAX_TEXT, "%s\n", rest + 1);
    nsteps++;
  }
  fclose(f);
  return 0;
}

int main(int argc, char **argv) {
  if (argc != 5) {
    fprintf(stderr, "usage: %s FIRMWARE.elf SCRIPT DURATION_MS CAPTURE\n", argv[0]);
    return 2;
  }
  if (read_script(argv[2]) != 0) return 2;
  unsigned long duration_ms = strtoul(argv[3], NULL, 10);
  capture = fopen(argv[4], "wb");
  if (!capture) {
    perror(argv[4]);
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
  flags &= ~AVR_UART_FLAG_STDIO;  // no console echo: the bytes go to stdout raw
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_output, NULL);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), on_xon, NULL);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), on_xoff, NULL);
  avr_irq_t *input = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);

  const avr_cycle_count_t cycles_per_ms = fw.frequency / 1000;
  int step = 0;
  size_t sent = 0;
  for (;;) {
    int state = avr_run(avr);
    if (state == cpu_Done || state == cpu_Crashed) {
      fprintf(stderr, "uart_session: the firmware stopped (state %d)\n", state);
      break;
    }
    unsigned long now_ms = (unsigned long)(avr->cycle / cycles_per_ms);
    if (now_ms >= duration_ms) break;
    if (step < nsteps && now_ms >= steps[step].ms && !xoff) {
      avr_raise_irq(input, (uint8_t)steps[step].text[sent++]);
      if (steps[step].text[sent] == '\0') {
        step++;
        sent = 0;
      }
    }
  }
  fclose(capture);
  return 0;
}
