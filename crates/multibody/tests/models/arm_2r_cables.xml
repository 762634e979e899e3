<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE cables SYSTEM "../../../templates/cables.dtd">
<cables default_cable_set="muscles">
  <cable_set id="muscles">
    <cable_ideal name="flexor 1" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>200</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.1 0.0 0.15</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.3 0.0 0.05</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="extensor 1" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>200</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.1 0.0 -0.15</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.3 0.0 -0.05</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="flexor 2" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>150</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-0.05 0.0 0.2</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.2 0.0 0.06</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.45 0.0 0.06</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>0.15 0.0 0.04</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="extensor 2" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>150</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-0.05 0.0 -0.2</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.2 0.0 -0.06</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.45 0.0 -0.06</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>0.15 0.0 -0.04</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="biarticular" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>120</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>1</link>
          <location>0.1 0.0 0.07</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>0.3 0.0 0.03</location>
        </attachment>
      </attachments>
    </cable_ideal>
  </cable_set>
</cables>
