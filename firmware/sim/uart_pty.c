// uart_pty: runs the firmware ELF in simavr with UART0 on a pseudo-terminal, paced to real time,
// so a host program (`sonarmap robot --port PATH`) talks to the simulated robot as to a USB
// serial port.
//
//   uart_pty FIRMWARE.elf [SECONDS]
//
// Prints the terminal's path on the first line of stdout, then runs for SECONDS of simulated time
// (default 120) or until stdin closes. Bytes the host writes go into UART0 (one at a time, when
// the UART is ready for input); every byte the firmware writes to UART0 goes to the host. The
// terminal is raw (no echo, no line editing) from the start and stays open between host
// programs, so nothing the firmware says is lost while no host is connected. The firmware does
// not reboot when a host opens the port (no DTR reset here): a host that missed the boot HELLO
// gets it by asking with INFO.
#define _DEFAULT_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <sim_avr.h>
#include <sim_elf.h>
#include <avr_uart.h>

static int master = -1;
static int xoff = 0;

static void on_output(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  (void)param;
  unsigned char c = (unsigned char)(value & 0xFF);
  // Non-blocking: when the terminal's buffer is full (no host reading for a long time), drop.
  if (write(master, &c, 1) < 0 && errno != EAGAIN) perror("uart_pty: write");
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

static double wall_ms(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1000.0 + t.tv_nsec / 1e6;
}

int main(int argc, char **argv) {
  if (argc < 2 || argc > 3) {
    fprintf(stderr, "usage: %s FIRMWARE.elf [SECONDS]\n", argv[0]);
    return 2;
  }
  double duration_ms = 1000.0 * (argc == 3 ? atof(argv[2]) : 120.0);

  struct termios raw;
  memset(&raw, 0, sizeof raw);
  cfmakeraw(&raw);
  cfsetispeed(&raw, B115200);
  cfsetospeed(&raw, B115200);
  int slave = -1;
  char name[256];
  if (openpty(&master, &slave, name, &raw, NULL) != 0) {
    perror("uart_pty: openpty");
    return 1;
  }
  fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
  // First, before simavr logs anything on stdout.
  printf("%s\n", name);
  fflush(stdout);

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
  flags &= ~AVR_UART_FLAG_STDIO;
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_output, NULL);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), on_xon, NULL);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), on_xoff, NULL);
  avr_irq_t *input = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);

  const avr_cycle_count_t cycles_per_ms = fw.frequency / 1000;
  const double start = wall_ms();
  unsigned char in[256];
  size_t in_len = 0, in_at = 0;
  unsigned long steps = 0;
  for (;;) {
    int state = avr_run(avr);
    if (state == cpu_Done || state == cpu_Crashed) {
      fprintf(stderr, "uart_pty: the firmware stopped (state %d)\n", state);
      break;
    }
    if (++steps % 2000 != 0) {
      // Feed one pending byte per instruction batch when the UART takes input.
      if (in_at < in_len && !xoff) avr_raise_irq(input, in[in_at++]);
      continue;
    }
    double sim_ms = (double)(avr->cycle / cycles_per_ms);
    if (sim_ms >= duration_ms) break;
    if (in_at == in_len) {
      ssize_t n = read(master, in, sizeof in);
      if (n > 0) {
        in_len = (size_t)n;
        in_at = 0;
      }
    }
    if (in_at < in_len && !xoff) avr_raise_irq(input, in[in_at++]);
    // Real time: never run ahead of the wall clock (waiting on stdin); stop when stdin closes.
    double ahead = sim_ms - (wall_ms() - start);
    struct pollfd p = {.fd = 0, .events = POLLIN};
    if (poll(&p, 1, ahead > 2.0 ? (int)ahead : 0) > 0) {
      char c;
      if (read(0, &c, 1) <= 0) break;
    }
  }
  close(slave);
  close(master);
  return 0;
}
