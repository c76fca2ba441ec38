// sonarmap_robot: reference firmware for the sonarmap wire protocol, version 1 (docs/protocol.md).
//
// Hardware: Arduino Mega 2560, 12 HC-SR04 sonars in a ring, two DC motors on an L298N driver,
// optional single-channel wheel encoders and an optional bumper switch. See firmware/README.md
// for the wiring table. Everything a builder may change is in the "Robot description" block.
//
// Lines are "$BODY*CK\r\n" with CK the CRC-8/SMBUS (poly 0x07, init 0) of BODY in two hex digits
// (protocol version 1, spoken from boot), or after the host asked for version 2 with VERSION, the
// CRC-16/XMODEM (poly 0x1021, init 0) in four.
// The robot announces HELLO at boot, answers each command once, and stops the motors when no
// host command it could read (not a bad line, not its own output echoed back) has arrived for
// WATCHDOG_MS.

#include <Arduino.h>

// ---------------------------------------------------------------------------------------------
// Protocol constants (must match docs/protocol.md)

#define PROTOCOL_VERSION 2  // the highest it speaks; it boots in version 1
#define MAX_BODY_LEN 240
#define LINE_CONTENT_MAX (MAX_BODY_LEN + 6)  // body, '*', four hex digits (two in version 1), CR
#define WATCHDOG_MS 1000UL
#define RX_BYTES_PER_PASS 64  // received bytes handled per pass of loop()
#define BAUD 115200
#define MAX_FIELDS 5

#define ERR_BAD_CHECKSUM 1
#define ERR_MALFORMED 2
#define ERR_OVERLONG 3
#define ERR_UNKNOWN_COMMAND 4
#define ERR_BAD_ARGUMENT 5
#define ERR_SENSOR 6
#define ERR_UNSUPPORTED 8

// ---------------------------------------------------------------------------------------------
// Robot description (edit for your robot)

#define ROBOT_NAME "sonarmap-mega"
#define FIRMWARE_NAME "sonarmap-fw-0.1.0"

#define NUM_SONARS 12
// Bearing of each sonar in degrees, counter-clockwise from forward; sonar 0 looks forward.
const int16_t BEARING_DEG[NUM_SONARS] = {0, 30, 60, 90, 120, 150, 180, -150, -120, -90, -60, -30};
const uint8_t TRIG_PIN[NUM_SONARS] = {22, 24, 26, 28, 30, 32, 34, 36, 38, 40, 42, 44};
const uint8_t ECHO_PIN[NUM_SONARS] = {23, 25, 27, 29, 31, 33, 35, 37, 39, 41, 43, 45};
// Firing order: neighbours are never fired one after the other, to limit cross-talk.
const uint8_t FIRE_ORDER[NUM_SONARS] = {0, 6, 3, 9, 1, 7, 4, 10, 2, 8, 5, 11};
#define MAX_RANGE_CM 250
#define US_PER_CM 58.0f           // echo round trip at 343 m/s
#define SONAR_GAP_MS 2            // quiet time between two pings

#define WHEEL_BASE_CM 30.0f
#define MAX_WHEEL_SPEED_CM_S 40.0f  // wheel speed at PWM 255 (measure it on your robot)
#define MIN_PWM 60                  // below this the motors do not turn
#define STEP_SPEED_CM_S 20.0f
#define TURN_WHEEL_SPEED_CM_S 12.0f

// L298N: left motor on ENA/IN1/IN2, right motor on ENB/IN3/IN4.
#define PIN_ENA 5
#define PIN_IN1 7
#define PIN_IN2 8
#define PIN_ENB 6
#define PIN_IN3 9
#define PIN_IN4 10

// Optional wheel encoders (single channel, one interrupt pin per wheel).
#define USE_ENCODERS 0
#define PIN_ENC_LEFT 2
#define PIN_ENC_RIGHT 3
#define ENCODER_TICKS_PER_CM 4.0f

// Optional bumper switch to ground (input with pull-up, LOW = pressed).
#define USE_BUMPER 0
#define PIN_BUMPER 18

#define CONTROL_PERIOD_MS 20

// ---------------------------------------------------------------------------------------------
// State (declared before any function: the Arduino IDE puts its prototypes there)

enum MotionKind { MOTION_NONE, MOTION_STEP, MOTION_TURN, MOTION_DRIVE };
static MotionKind motion = MOTION_NONE;
static long motionSeq = 0;
static float motionTarget = 0;  // cm for a step, degrees for a turn
static float doneCm = 0, doneDeg = 0;

#define SCAN_QUEUE 4
static long scanQueue[SCAN_QUEUE];  // SCAN commands waiting for the running scan to end
static uint8_t scanQueued = 0;

// ---------------------------------------------------------------------------------------------
// Output: lines are built in `out`, then framed and sent.

static char out[MAX_BODY_LEN + 1];
static uint8_t outLen = 0;

static uint8_t wireVersion = 1;  // the protocol version spoken now: 1 from boot

static uint16_t crc16(const char *s, uint8_t n) {
  uint16_t crc = 0;
  for (uint8_t i = 0; i < n; i++) {
    crc ^= (uint16_t)(uint8_t)s[i] << 8;
    for (uint8_t b = 0; b < 8; b++) crc = (crc & 0x8000) ? (uint16_t)((crc << 1) ^ 0x1021) : (uint16_t)(crc << 1);
  }
  return crc;
}

static uint8_t crc8(const char *s, uint8_t n) {
  uint8_t crc = 0;
  for (uint8_t i = 0; i < n; i++) {
    crc ^= (uint8_t)s[i];
    for (uint8_t b = 0; b < 8; b++) crc = (crc & 0x80) ? (uint8_t)((crc << 1) ^ 0x07) : (uint8_t)(crc << 1);
  }
  return crc;
}

static void startLine(const char *tag) {
  outLen = 0;
  while (*tag && outLen < MAX_BODY_LEN) out[outLen++] = *tag++;
}

static void putChar(char c) {
  if (outLen < MAX_BODY_LEN) out[outLen++] = c;
}

static void putText(const char *s) {
  for (; *s; s++) {
    char c = *s;
    putChar((c < 0x20 || c > 0x7E || c == '$' || c == '*') ? '?' : c);
  }
}

static void putField(const char *s) {
  putChar(',');
  putText(s);
}

static void putNumber(unsigned long v) {
  char digits[10];
  uint8_t n = 0;
  do {
    digits[n++] = (char)('0' + v % 10);
    v /= 10;
  } while (v && n < sizeof digits);
  while (n) putChar(digits[--n]);
}

static void putUint(unsigned long v) {
  putChar(',');
  putNumber(v);
}

// ",<x>" rounded to a tenth, without a trailing ".0" and without "-0".
static void putDec(float x) {
  if (isnan(x)) x = 0;
  if (x > 999999.9f) x = 999999.9f;
  if (x < -999999.9f) x = -999999.9f;
  long t = lround(x * 10.0f);
  putChar(',');
  if (t < 0) putChar('-');
  unsigned long m = t < 0 ? (unsigned long)(-t) : (unsigned long)t;
  putNumber(m / 10);
  if (m % 10) {
    putChar('.');
    putChar((char)('0' + m % 10));
  }
}

static void putSeq(long seq) {  // seq < 0: none
  if (seq < 0) putField("-");
  else putUint((unsigned long)seq);
}

static void send() {
  static const char HEX_DIGITS[] = "0123456789ABCDEF";
  uint16_t crc = wireVersion == 2 ? crc16(out, outLen) : crc8(out, outLen);
  Serial.write('$');
  Serial.write((const uint8_t *)out, outLen);
  Serial.write('*');
  for (int8_t shift = wireVersion == 2 ? 12 : 4; shift >= 0; shift -= 4) Serial.write(HEX_DIGITS[(crc >> shift) & 0x0F]);
  Serial.write("\r\n");
}

static void sendError(long seq, uint8_t code, const char *text) {
  startLine("ERR");
  putSeq(seq);
  putUint(code);
  putField(text);
  send();
}

static void sendHello() {
  startLine("HELLO");
  putUint(wireVersion);
  putUint(NUM_SONARS);
  for (uint8_t i = 0; i < NUM_SONARS; i++) putDec(BEARING_DEG[i]);
  putDec(MAX_RANGE_CM);
  putDec(WHEEL_BASE_CM);
  putField(ROBOT_NAME);
  putField(FIRMWARE_NAME);
  send();
}

// ---------------------------------------------------------------------------------------------
// Motors, odometry, motions

static float cmdLeft = 0, cmdRight = 0;  // commanded wheel speeds, cm/s
static float poseX = 0, poseY = 0, poseTheta = 0;  // cm, cm, rad (odometry frame: boot pose)
static unsigned long lastControlMs = 0;

#if USE_ENCODERS
static volatile unsigned long encLeft = 0, encRight = 0;
static void onEncLeft() { encLeft++; }
static void onEncRight() { encRight++; }
#endif


static void setWheel(uint8_t en, uint8_t inA, uint8_t inB, float speed) {
  int pwm = (int)(fabs(speed) / MAX_WHEEL_SPEED_CM_S * 255.0f + 0.5f);
  if (pwm > 255) pwm = 255;
  if (pwm > 0 && pwm < MIN_PWM) pwm = MIN_PWM;
  digitalWrite(inA, speed > 0 ? HIGH : LOW);
  digitalWrite(inB, speed < 0 ? HIGH : LOW);
  analogWrite(en, speed == 0 ? 0 : pwm);
}

static void setSpeeds(float left, float right) {
  cmdLeft = left;
  cmdRight = right;
  setWheel(PIN_ENA, PIN_IN1, PIN_IN2, left);
  setWheel(PIN_ENB, PIN_IN3, PIN_IN4, right);
}

static void sendOdometry() {
  startLine("ODOM");
  putUint(millis());
  putDec(poseX);
  putDec(poseY);
  float deg = poseTheta * 57.29578f;
  while (deg > 180.0f) deg -= 360.0f;
  while (deg <= -180.0f) deg += 360.0f;
  putDec(deg);
  send();
}

// Ends the running motion: motors off, DONE with what was done, then ODOM.
static void endMotion(char end) {
  setSpeeds(0, 0);
  if (motion == MOTION_NONE) return;
  startLine("DONE");
  putUint((unsigned long)motionSeq);
  putDec(doneCm);
  putDec(doneDeg);
  putChar(',');
  putChar(end);
  send();
  motion = MOTION_NONE;
  sendOdometry();
}

static void startMotion(MotionKind kind, long seq, float target, float left, float right) {
  if (motion != MOTION_NONE) endMotion('S');
  motion = kind;
  motionSeq = seq;
  motionTarget = target;
  doneCm = 0;
  doneDeg = 0;
  if ((kind == MOTION_STEP || kind == MOTION_TURN) && target == 0) {
    endMotion('C');
    return;
  }
  setSpeeds(left, right);
}

// Dead reckoning and motion control, every CONTROL_PERIOD_MS.
static void control(unsigned long now) {
  float dt = (now - lastControlMs) / 1000.0f;
  lastControlMs = now;
  float dl, dr;
#if USE_ENCODERS
  noInterrupts();
  unsigned long l = encLeft, r = encRight;
  encLeft = 0;
  encRight = 0;
  interrupts();
  dl = (cmdLeft < 0 ? -1.0f : 1.0f) * l / ENCODER_TICKS_PER_CM;
  dr = (cmdRight < 0 ? -1.0f : 1.0f) * r / ENCODER_TICKS_PER_CM;
#else
  dl = cmdLeft * dt;
  dr = cmdRight * dt;
#endif
  float d = 0.5f * (dl + dr);
  float dTheta = (dr - dl) / WHEEL_BASE_CM;
  poseX += d * cos(poseTheta + 0.5f * dTheta);
  poseY += d * sin(poseTheta + 0.5f * dTheta);
  poseTheta += dTheta;
  if (motion == MOTION_NONE) return;
  doneCm += d;
  doneDeg += dTheta * 57.29578f;
#if USE_BUMPER
  if (digitalRead(PIN_BUMPER) == LOW) {
    endMotion('B');
    return;
  }
#endif
  if (motion == MOTION_STEP && fabs(doneCm) >= fabs(motionTarget)) endMotion('C');
  else if (motion == MOTION_TURN && fabs(doneDeg) >= fabs(motionTarget)) endMotion('C');
}

// ---------------------------------------------------------------------------------------------
// Sonars: one ping per loop pass, so the serial line and the motors are served between pings.

static float ranges[NUM_SONARS];
static int8_t scanIndex = -1;  // -1: no scan running
static long scanSeq = 0;
static long streamSeq = 0;
static unsigned long streamPeriodMs = 0, nextStreamMs = 0;  // period 0: not streaming

static float pingCm(uint8_t i) {
  digitalWrite(TRIG_PIN[i], LOW);
  delayMicroseconds(2);
  digitalWrite(TRIG_PIN[i], HIGH);
  delayMicroseconds(10);
  digitalWrite(TRIG_PIN[i], LOW);
  unsigned long us = pulseIn(ECHO_PIN[i], HIGH, (unsigned long)(MAX_RANGE_CM * US_PER_CM) + 200UL);
  float cm = us / US_PER_CM;
  return (us == 0 || cm > MAX_RANGE_CM) ? MAX_RANGE_CM : cm;
}

static void sonarStep(unsigned long now) {
  if (scanIndex < 0) {
    if (scanQueued) {
      scanSeq = scanQueue[0];
      for (uint8_t i = 1; i < scanQueued; i++) scanQueue[i - 1] = scanQueue[i];
      scanQueued--;
      scanIndex = 0;
    } else if (streamPeriodMs && (long)(now - nextStreamMs) >= 0) {
      scanSeq = streamSeq;
      nextStreamMs += streamPeriodMs;
      if ((long)(now - nextStreamMs) >= 0) nextStreamMs = now + streamPeriodMs;
      scanIndex = 0;
    } else {
      return;
    }
  }
  uint8_t s = FIRE_ORDER[scanIndex];
  ranges[s] = pingCm(s);
  delay(SONAR_GAP_MS);
  if (++scanIndex < NUM_SONARS) return;
  scanIndex = -1;
  startLine("SONAR");
  putUint((unsigned long)scanSeq);
  putUint(millis());
  for (uint8_t i = 0; i < NUM_SONARS; i++) putDec(ranges[i]);
  send();
  sendOdometry();
}

// ---------------------------------------------------------------------------------------------
// Input: the receiving rules of docs/protocol.md section 2, byte by byte.

static char line[LINE_CONTENT_MAX + 1];
static uint8_t lineLen = 0;
static bool inLine = false;
static unsigned long lastRxMs = 0;

// [0-9]{1,5} up to 65535, or -1.
static long parseSeq(const char *s) {
  long v = 0;
  uint8_t n = 0;
  for (; *s; s++, n++) {
    if (*s < '0' || *s > '9' || n >= 5) return -1;
    v = v * 10 + (*s - '0');
  }
  return (n == 0 || v > 65535L) ? -1 : v;
}

// -?[0-9]{1,7}(.[0-9]{1,3})? within [lo, hi]: the value in thousandths, exactly. lo and hi are
// in thousandths too, so the range check is the codec's (`STEP,1,1000.04` is out of range, not
// rounded into it).
static bool parseDec(const char *s, long lo, long hi, long *milli) {
  bool negative = (*s == '-');
  if (negative) s++;
  long ip = 0;
  uint8_t n = 0;
  for (; *s >= '0' && *s <= '9'; s++, n++) {
    if (n >= 7) return false;
    ip = ip * 10 + (*s - '0');
  }
  if (n == 0) return false;
  long frac = 0;
  if (*s == '.') {
    s++;
    uint8_t f = 0;
    for (; *s >= '0' && *s <= '9'; s++, f++) {
      if (f >= 3) return false;
      frac = frac * 10 + (*s - '0');
    }
    if (f == 0) return false;
    for (; f < 3; f++) frac *= 10;
  }
  if (*s) return false;
  if (ip > 1000000L) return false;  // outside every range (and ip * 1000 would not fit a long)
  long v = ip * 1000L + frac;
  if (negative) v = -v;
  if (v < lo || v > hi) return false;
  *milli = v;
  return true;
}

// Tags of the robot's own messages: a line with one of them is the robot's output coming back
// (a link that echoes), not a command.
static bool isRobotTag(const char *tag) {
  static const char *const TAGS[] = {"HELLO", "PONG", "OK", "SONAR", "DONE", "ODOM", "ERR", "LOG"};
  for (uint8_t i = 0; i < sizeof TAGS / sizeof TAGS[0]; i++)
    if (!strcmp(tag, TAGS[i])) return true;
  return false;
}

// A body whose checksum verified, in a line of protocol version `version`. Only a line that reads
// as a host command (known tag, every field present and in range) of the version spoken feeds the
// watchdog: not the robot's own lines echoed back, not a line answered with ERR.
static void handleBody(char *body, uint8_t version) {
  char *field[MAX_FIELDS];
  uint8_t n = 0;
  field[n++] = body;
  for (char *p = body; *p; p++) {
    if (*p == ',') {
      *p = '\0';
      if (n == MAX_FIELDS) {
        n++;
        break;
      }
      field[n++] = p + 1;
    }
  }
  const char *tag = field[0];
  if (isRobotTag(tag)) return;  // an echo: no answer (an answer would echo back too)
  long seq = n > 1 ? parseSeq(field[1]) : -1;
  uint8_t args;  // fields after tag and seq
  if (!strcmp(tag, "PING") || !strcmp(tag, "INFO") || !strcmp(tag, "SCAN") || !strcmp(tag, "STOP") ||
      !strcmp(tag, "KEEP")) args = 0;
  else if (!strcmp(tag, "STREAM") || !strcmp(tag, "STEP") || !strcmp(tag, "TURN") || !strcmp(tag, "VERSION"))
    args = 1;
  else if (!strcmp(tag, "DRIVE")) args = 2;
  else {
    sendError(seq, ERR_UNKNOWN_COMMAND, "unknown command");
    return;
  }
  if (seq < 0) {
    sendError(-1, ERR_BAD_ARGUMENT, "field seq: expected a sequence id from 0 to 65535");
    return;
  }
  if (n != 2 + args) {
    sendError(seq, ERR_BAD_ARGUMENT, "wrong number of fields");
    return;
  }
  // Arguments in thousandths.
  long a = 0, b = 0;
  if (!strcmp(tag, "STREAM") && !parseDec(field[2], 0, 50000L, &a)) {
    sendError(seq, ERR_BAD_ARGUMENT, "field rate_hz: expected a rate in Hz from 0 to 50");
    return;
  }
  if (!strcmp(tag, "STEP") && !parseDec(field[2], -1000000L, 1000000L, &a)) {
    sendError(seq, ERR_BAD_ARGUMENT, "field distance_cm: expected a distance in cm from -1000 to 1000");
    return;
  }
  if (!strcmp(tag, "TURN") && !parseDec(field[2], -360000L, 360000L, &a)) {
    sendError(seq, ERR_BAD_ARGUMENT, "field angle_deg: expected an angle in degrees from -360 to 360");
    return;
  }
  if (!strcmp(tag, "DRIVE") && (!parseDec(field[2], -500000L, 500000L, &a) || !parseDec(field[3], -500000L, 500000L, &b))) {
    sendError(seq, ERR_BAD_ARGUMENT, "wheel speeds: expected cm/s from -500 to 500");
    return;
  }
  long asked = !strcmp(tag, "VERSION") ? parseSeq(field[2]) : 0;  // [0-9]{1,5} up to 65535
  if (asked < 0) {
    sendError(seq, ERR_BAD_ARGUMENT, "field version: expected a protocol version from 0 to 65535");
    return;
  }
  if (version != wireVersion) {
    // Speaking version 2, a version 1 command takes it back to version 1 (a version 1 host, or one
    // that opened the port without a reset); a version 2 line is malformed in version 1.
    if (wireVersion == 2) {
      wireVersion = 1;
    } else {
      sendError(-1, ERR_MALFORMED, "expected a checksum of two hex digits (protocol version 1)");
      return;
    }
  }
  lastRxMs = millis();  // a live host: feed the watchdog
  if (!strcmp(tag, "PING")) {
    startLine("PONG");
    putUint((unsigned long)seq);
    putUint(millis());
    send();
  } else if (!strcmp(tag, "INFO")) {
    sendHello();
  } else if (!strcmp(tag, "SCAN")) {
    if (scanQueued == SCAN_QUEUE) {
      sendError(seq, ERR_SENSOR, "scan queue full");
      return;
    }
    scanQueue[scanQueued++] = seq;
  } else if (!strcmp(tag, "STREAM")) {
    startLine("OK");
    putUint((unsigned long)seq);
    send();
    streamSeq = seq;
    streamPeriodMs = a ? 1000000UL / (unsigned long)a : 0;
    nextStreamMs = millis();
  } else if (!strcmp(tag, "STEP")) {
    float v = a < 0 ? -STEP_SPEED_CM_S : STEP_SPEED_CM_S;
    startMotion(MOTION_STEP, seq, a / 1000.0f, v, v);
  } else if (!strcmp(tag, "TURN")) {
    float v = a < 0 ? -TURN_WHEEL_SPEED_CM_S : TURN_WHEEL_SPEED_CM_S;
    startMotion(MOTION_TURN, seq, a / 1000.0f, -v, v);
  } else if (!strcmp(tag, "DRIVE")) {
    startMotion(MOTION_DRIVE, seq, 0, a / 1000.0f, b / 1000.0f);
  } else if (!strcmp(tag, "STOP")) {
    endMotion('S');
    startLine("OK");
    putUint((unsigned long)seq);
    send();
  } else if (!strcmp(tag, "VERSION")) {
    if (asked != 1 && asked != 2) {
      sendError(seq, ERR_UNSUPPORTED, "protocol version unsupported: this robot speaks 1 and 2");
      return;
    }
    wireVersion = (uint8_t)asked;
    sendHello();  // already in the new version
  }
  // KEEP: no answer; the watchdog was fed above.
}

static int8_t hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

static void handleLine() {
  uint8_t n = lineLen;
  if (n && line[n - 1] == '\r') n--;
  uint8_t star = 0;
  while (star < n && line[star] != '*') star++;
  // The checksum's length says the line's version: two hex digits 1, four 2.
  uint8_t digits = star < n ? n - star - 1 : 0;
  bool hex = digits == 2 || digits == 4;
  for (uint8_t i = 1; hex && i <= digits; i++) hex = hexValue(line[star + i]) >= 0;
  if (!hex) {
    sendError(-1, ERR_MALFORMED, "expected an asterisk and two or four hex digits at the end of the line");
    return;
  }
  if (star > MAX_BODY_LEN) {
    sendError(-1, ERR_OVERLONG, "line too long");
    return;
  }
  uint16_t received = 0;
  for (uint8_t i = 1; i <= digits; i++) received = (uint16_t)((received << 4) | hexValue(line[star + i]));
  if (received != (digits == 4 ? crc16(line, star) : crc8(line, star))) {
    sendError(-1, ERR_BAD_CHECKSUM, "bad checksum");
    return;
  }
  for (uint8_t i = 0; i < star; i++) {
    if (line[i] < 0x20 || line[i] > 0x7E) {
      sendError(-1, ERR_MALFORMED, "expected printable ASCII in the body");
      return;
    }
  }
  line[star] = '\0';
  handleBody(line, digits == 4 ? 2 : 1);
}

static void receive(char c) {
  if (c == '$') {
    if (inLine) sendError(-1, ERR_MALFORMED, "line cut off by a new dollar sign");
    inLine = true;
    lineLen = 0;
  } else if (!inLine) {
    // noise between lines: discarded
  } else if (c == '\n') {
    inLine = false;
    handleLine();
  } else if (lineLen >= LINE_CONTENT_MAX) {
    inLine = false;
    sendError(-1, ERR_OVERLONG, "no line feed within 248 bytes");
  } else {
    line[lineLen++] = c;
  }
}

// ---------------------------------------------------------------------------------------------

void setup() {
  Serial.begin(BAUD);
  for (uint8_t i = 0; i < NUM_SONARS; i++) {
    pinMode(TRIG_PIN[i], OUTPUT);
    digitalWrite(TRIG_PIN[i], LOW);
    pinMode(ECHO_PIN[i], INPUT);
  }
  const uint8_t motorPins[] = {PIN_ENA, PIN_IN1, PIN_IN2, PIN_ENB, PIN_IN3, PIN_IN4};
  for (uint8_t i = 0; i < sizeof motorPins; i++) pinMode(motorPins[i], OUTPUT);
  setSpeeds(0, 0);
#if USE_ENCODERS
  pinMode(PIN_ENC_LEFT, INPUT_PULLUP);
  pinMode(PIN_ENC_RIGHT, INPUT_PULLUP);
  attachInterrupt(digitalPinToInterrupt(PIN_ENC_LEFT), onEncLeft, CHANGE);
  attachInterrupt(digitalPinToInterrupt(PIN_ENC_RIGHT), onEncRight, CHANGE);
#endif
#if USE_BUMPER
  pinMode(PIN_BUMPER, INPUT_PULLUP);
#endif
  sendHello();
  lastRxMs = lastControlMs = millis();
}

void loop() {
  // A bounded number of bytes per pass: a flood of lines (each answered with ERR, whose sending
  // blocks when the transmit buffer is full) cannot keep the watchdog and motion control below
  // from running.
  for (uint8_t n = 0; n < RX_BYTES_PER_PASS && Serial.available() > 0; n++) receive((char)Serial.read());
  unsigned long now = millis();
  if (now - lastControlMs >= CONTROL_PERIOD_MS) control(now);
  if (motion != MOTION_NONE && now - lastRxMs >= WATCHDOG_MS) endMotion('W');
  sonarStep(now);
}
